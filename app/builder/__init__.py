"""The hierarchy builder: edit a scene's action hierarchy in the workbench.

* :mod:`hcsp_app.builder.model` — the draft as plain data (:class:`SceneDraft`,
  :class:`Hierarchy`, :class:`ActionNode`) and its edits;
* :mod:`hcsp_app.builder.fields` — parameter forms generated from the registry's
  :class:`~hcsp.scene.ParamSpec` schemas;
* :mod:`hcsp_app.builder.validate` — the scene loader's checks on every edit, in the
  scene's already built world;
* :mod:`hcsp_app.builder.files` — where files may be saved and loaded, safe writing;
* :mod:`hcsp_app.builder.panel` — the viser GUI (tree, editor, palette, save/load).
"""
