# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
A mapping of bounded size that drops its least recently used entry first.

A :class:`~mctraj_planner.core.solve.Planner` keeps what it builds for a
request in two of these, so that a worker serving varied requests for weeks
holds a bounded amount of memory: the problem structures (and gravity
variants of a robot), at most ``max_problems`` (default 4), and the paper
guess's forward simulations, at most ``max_guesses`` (default 16). The
physical models of :mod:`~mctraj_planner.core.mechanism` are kept in one too.
"""

import collections
from typing import Any, Callable, Hashable


class LRU(collections.OrderedDict):
    """
    An ``OrderedDict`` of at most ``maxsize`` entries, least recently used first.

    Reading an entry (``cache[key]``) or writing it makes it the most
    recently used; a write beyond ``maxsize`` entries drops the least
    recently used ones. ``key in cache`` does not count as a use.

    Parameters
    ----------
    maxsize : int
        Most entries kept, >= 1.

    """

    def __init__(self, maxsize: int) -> None:
        super().__init__()
        if int(maxsize) < 1:
            raise ValueError(f'an LRU keeps at least 1 entry, got maxsize {maxsize}')
        self.maxsize = int(maxsize)

    def __getitem__(self, key: Hashable) -> Any:
        """Return the entry of ``key`` and make it the most recently used."""
        value = super().__getitem__(key)
        self.move_to_end(key)
        return value

    def __setitem__(self, key: Hashable, value: Any) -> None:
        """Store an entry as the most recently used; drop the oldest beyond ``maxsize``."""
        super().__setitem__(key, value)
        self.move_to_end(key)
        while len(self) > self.maxsize:
            self.popitem(last=False)

    def drop(self, predicate: Callable[[Hashable], bool]) -> None:
        """Remove every entry whose key satisfies ``predicate``."""
        for key in [key for key in self if predicate(key)]:
            del self[key]
