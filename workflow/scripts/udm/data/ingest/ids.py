"""Identifiers: which instance an id names, and what a valid class / id looks like.

Class names are never parsed out of instance ids by splitting at "_" (the large
dataset has classes like ``coffee_mug``); they come from a folder name, from the
``<class>/`` prefix of a description id, or from an explicit ``class_regex``.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from dataclasses import dataclass, field

from udm.core.errors import InputError

# image id -> instance id: a trailing "_<video>_<frame>" (UW RGB-D naming)
DEFAULT_INSTANCE_REGEX = r"^(?P<instance>.+)_\d+_\d+$"

CLASS_NAME = re.compile(r"^[a-z0-9][a-z0-9_\-]*$")
ITEM_ID = re.compile(r"^[^\s/]+$")


def compile_id_regex(pattern: str, group: str, key: str) -> re.Pattern:
    """A config regex that must capture `group` (a named group, or the first group)."""
    try:
        rx = re.compile(pattern)
    except re.error as exc:
        raise InputError(None, f"{key}: invalid regular expression {pattern!r}: {exc}") from None
    if group not in rx.groupindex and rx.groups < 1:
        raise InputError(None, f"{key}: regex {pattern!r} needs a group (?P<{group}>...)")
    return rx


def captured(rx: re.Pattern, text: str, group: str) -> str | None:
    """The captured group if `rx` matches `text` (search, so anchors are the user's)."""
    m = rx.search(text)
    if m is None:
        return None
    return m.group(group) if group in rx.groupindex else m.group(1)


def check_class_name(name: str, path: object, where: object) -> None:
    if not CLASS_NAME.match(name):
        raise InputError(
            path,
            f"class name {name!r} is not lowercase ASCII letters, digits, '_' or '-'",
            where,
        )


def check_item_id(item: str, path: object, where: object, what: str = "id") -> None:
    if not ITEM_ID.match(item):
        raise InputError(path, f"{what} {item!r} is empty or contains whitespace or '/'", where)


@dataclass(frozen=True)
class InstanceIndex:
    """Maps an id found in a text file (instance or image id) to an instance id.

    `instances` is None when no images or feature table define the instance list;
    then image-looking ids are reduced by `instance_regex` and every other id is
    taken as an instance id.
    """

    instances: frozenset[str] | None
    image_to_instance: Mapping[str, str] = field(default_factory=dict)
    instance_regex: re.Pattern = re.compile(DEFAULT_INSTANCE_REGEX)

    def resolve(self, item: str) -> str | None:
        if self.instances is not None:
            if item in self.instances:
                return item
            return self.image_to_instance.get(item)
        return captured(self.instance_regex, item, "instance") or item
