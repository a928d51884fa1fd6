"""The 2018 platform-independent TAMP benchmark (Lagriffoul et al., RA-L 2018) as hcsp scenes.

:func:`~hcsp.importers.tamp2018.importer.import_problem` reads a problem's XML
scene, PDDL domain and problem and writes a scene file that ``hcsp plan`` and
the workbench load like any other (``hcsp import tamp2018 ...``).
"""
