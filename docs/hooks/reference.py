"""mkdocs hook: generate the reference pages from the code at build time.

``docs/reference/scene-files.md`` comes from the registries
(:func:`hcsp.scene.reference.scene_reference`), ``docs/reference/cli.md`` from
the argument parsers (:func:`hcsp.cli.reference.cli_reference`). Neither file
exists in the repository, so neither can drift from the code. Installed
``hcsp.plugins`` entry points load first (as for every ``hcsp`` command; not
with ``HCSP_NO_PLUGINS=1``), so their types are documented too.
"""

from __future__ import annotations

from mkdocs.config.defaults import MkDocsConfig
from mkdocs.structure.files import File, Files

from hcsp.cli.reference import cli_reference
from hcsp.scene.plugins import load_entry_point_plugins
from hcsp.scene.reference import scene_reference

PAGES = {
    "reference/scene-files.md": scene_reference,
    "reference/cli.md": cli_reference,
}


def on_files(files: Files, config: MkDocsConfig) -> Files:
    load_entry_point_plugins()
    for src_uri, render in PAGES.items():
        files.append(File.generated(config, src_uri, content=render()))
    return files
