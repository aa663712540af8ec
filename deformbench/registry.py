"""Named registries (team laws, control laws) and the "did you mean" hint of their errors."""

from __future__ import annotations

import difflib
from collections.abc import Iterable, Iterator
from typing import Generic, TypeVar

from deformbench.errors import ConfigError

__all__ = ["Registry", "did_you_mean"]

T = TypeVar("T")


def did_you_mean(name: object, choices: Iterable[str], *, what: str = "") -> str:
    """The hint for a misspelt ``name``: " (did you mean 'x'?)" with the closest of ``choices``.

    Args:
        name: what the user gave; only text is compared (any other value gets no hint, and is
            never converted: it may be huge).
        choices: the valid names.
        what: words put before the suggestion, e.g. "the shipped experiment".

    Returns:
        The hint, starting with a space, or "" when no choice is close enough.
    """
    if not isinstance(name, str) or len(name) > 200:
        return ""
    close = difflib.get_close_matches(name, list(choices), n=1)
    if not close:
        return ""
    return f" (did you mean {what + ' ' if what else ''}{close[0]!r}?)"


class Registry(Generic[T]):
    """Items of one kind by name, in registration order.

    Args:
        kind: what the items are, in the error messages ("law", "control law").
    """

    def __init__(self, kind: str):
        self.kind = kind
        self._items: dict[str, T] = {}

    def register(self, name: str, item: T) -> T:
        """Add ``item`` as ``name`` and return it; ValueError if ``name`` is taken."""
        if name in self._items:
            raise ValueError(f"a {self.kind} named {name!r} is registered already")
        self._items[name] = item
        return item

    def get(self, name: str) -> T:
        """The item registered as ``name``.

        Raises:
            ConfigError: ``name`` is unknown; the one-line message suggests the closest name
                and lists the available ones.
        """
        try:
            return self._items[name]
        except (KeyError, TypeError):
            hint = did_you_mean(name, self._items)
            raise ConfigError(f"unknown {self.kind} {name!r}{hint}; available: {', '.join(self._items)}") from None

    __getitem__ = get

    def unregister(self, name: str) -> T:
        """Remove ``name`` and return its item (e.g. to undo a test's registration); ConfigError
        if it is unknown."""
        item = self.get(name)
        del self._items[name]
        return item

    def names(self) -> list[str]:
        """The registered names, in registration order."""
        return list(self._items)

    def items(self) -> list[tuple[str, T]]:
        """(name, item) pairs, in registration order."""
        return list(self._items.items())

    def __contains__(self, name: object) -> bool:
        return name in self._items

    def __iter__(self) -> Iterator[str]:
        return iter(self._items)

    def __len__(self) -> int:
        return len(self._items)
