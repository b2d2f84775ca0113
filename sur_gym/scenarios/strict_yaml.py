"""YAML as a user means it: a repeated key is an error, not "the last one wins".

:func:`safe_load` is ``yaml.safe_load`` (no Python objects, no code) that also refuses a
key given twice in one mapping (keys merged in with ``<<: *anchor`` may be overridden, as
YAML intends) and documents that expand aliases more than :data:`MAX_ALIASES` times (the
"billion laughs": a few lines that validate as billions of values). Every refusal is a
``yaml.YAMLError`` with the line, so callers that already catch YAML errors name the file.
"""

from __future__ import annotations

from typing import Any

import yaml
from yaml.nodes import MappingNode

#: alias uses one document may have (the shipped configs use a handful)
MAX_ALIASES = 1_000


class StrictYAMLError(yaml.YAMLError):
    """A document that YAML would read but that is refused; the message is one line."""


class _StrictLoader(yaml.SafeLoader):
    def __init__(self, stream):
        super().__init__(stream)
        self._aliases = 0

    def compose_node(self, parent, index):
        if self.check_event(yaml.AliasEvent):
            self._aliases += 1
            if self._aliases > MAX_ALIASES:
                line = self.peek_event().start_mark.line + 1
                raise StrictYAMLError(f"line {line}: more than {MAX_ALIASES} alias uses "
                                      "(*name), refused")
        return super().compose_node(parent, index)

    def construct_mapping(self, node: MappingNode, deep: bool = False) -> dict[Any, Any]:
        seen: dict[Any, Any] = {}
        for key_node, _ in node.value:
            if key_node.tag == "tag:yaml.org,2002:merge":
                continue
            key = self.construct_object(key_node, deep=True)
            try:
                first = seen.setdefault(key, key_node.start_mark)
            except TypeError:  # an unhashable key: the base class says so
                break
            if first is not key_node.start_mark:
                raise StrictYAMLError(
                    f"line {key_node.start_mark.line + 1}: duplicate key {key!r} (first "
                    f"given on line {first.line + 1}; YAML would silently keep the last)")
        return super().construct_mapping(node, deep=deep)


def safe_load(text: str) -> Any:
    """``yaml.safe_load(text)``, refusing duplicate keys and alias bombs."""
    return yaml.load(text, Loader=_StrictLoader)  # a SafeLoader: no Python objects


def one_line(err: yaml.YAMLError) -> str:
    """A YAML error as one line, ``line L column C: problem`` (PyYAML's own message
    quotes the document over several lines)."""
    mark = getattr(err, "problem_mark", None)
    problem = getattr(err, "problem", None)
    if mark is None or problem is None:
        return " ".join(str(err).split())
    context = getattr(err, "context", None)
    return (f"line {mark.line + 1} column {mark.column + 1}: "
            + (f"{context}: " if context else "") + problem)
