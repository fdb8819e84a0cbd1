"""Which of a few things belong together: disjoint groups of the integers 0 … n − 1 (the
selected edges, the chains), joined pair by pair (union–find, without ranks: the groups
here hold tens of members)."""

from __future__ import annotations

from typing import List


class Groups:
    """Groups of 0 … n − 1, each its own at first: ``join(a, b)`` makes a's and b's one,
    ``root(k)`` names k's group (the same member for every member of a group)."""

    __slots__ = ("_parent",)

    def __init__(self, n: int) -> None:
        self._parent: List[int] = list(range(n))

    def root(self, k: int) -> int:
        parent = self._parent
        while parent[k] != k:
            k = parent[k]
        return k

    def join(self, a: int, b: int) -> None:
        self._parent[self.root(a)] = self.root(b)
