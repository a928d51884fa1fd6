"""Scene files as text: reading YAML safely and writing it back."""

from __future__ import annotations

import os
from collections.abc import Mapping
from typing import Any

import yaml

from hcsp.core.errors import SceneError


class _SceneYAMLLoader(yaml.SafeLoader):
    """:class:`yaml.SafeLoader` that also rejects a key given twice in one mapping."""


def _construct_unique_mapping(loader: yaml.SafeLoader, node: yaml.MappingNode) -> dict:
    seen: set[Any] = set()
    for key_node, _ in node.value:
        if key_node.tag == "tag:yaml.org,2002:merge":
            continue
        key = loader.construct_object(key_node, deep=True)
        try:
            duplicate = key in seen
        except TypeError:  # unhashable: construct_mapping reports it
            continue
        if duplicate:
            raise yaml.constructor.ConstructorError(
                None, None, f"duplicate key {key!r}", key_node.start_mark
            )
        seen.add(key)
    return loader.construct_mapping(node, deep=True)


_SceneYAMLLoader.add_constructor(
    yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_unique_mapping
)


def read_scene_data(path: str | os.PathLike[str]) -> Any:
    """The plain data in a scene file (not validated).

    Raises:
        SceneError: the file cannot be read or is not valid YAML.
    """
    source = os.fspath(path)
    try:
        with open(source, encoding="utf-8") as fh:
            text = fh.read()
    except FileNotFoundError:
        raise SceneError(source, "", "file not found") from None
    except IsADirectoryError:
        raise SceneError(source, "", "is a directory, not a scene file") from None
    except PermissionError:
        raise SceneError(source, "", "permission denied") from None
    except UnicodeDecodeError:
        raise SceneError(source, "", "not a text (UTF-8) file, so not YAML") from None
    except OSError as exc:
        raise SceneError(source, "", f"cannot read: {exc.strerror or exc}") from None
    return parse_scene_text(text, source)


def parse_scene_text(text: str, source: str) -> Any:
    """The plain data in a scene file's text (not validated); ``source`` names it in errors.

    Raises:
        SceneError: the text is not valid YAML.
    """
    try:
        return yaml.load(text, Loader=_SceneYAMLLoader)  # a SafeLoader: plain data only
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        where = f"line {mark.line + 1}" if mark is not None else ""
        column = f" (column {mark.column + 1})" if mark is not None else ""
        raise SceneError(source, where, f"not valid YAML: {exc.problem}{column}") from None
    except yaml.YAMLError as exc:
        raise SceneError(source, "", f"not valid YAML: {exc}") from None


def plain_data(value: Any) -> Any:
    if isinstance(value, Mapping):
        return {k: plain_data(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [plain_data(v) for v in value]
    return value


def dump_scene(data: Mapping[str, Any]) -> str:
    """Scene data as YAML text, keys in their given order (loads back equal)."""
    return yaml.safe_dump(
        plain_data(data), sort_keys=False, default_flow_style=False, allow_unicode=True
    )
