"""What the trials run by one worker share: compiled rules and memoised derived values.

A :class:`TrialContext` belongs to whoever runs trials (a pool worker's loop, the serial
executor, a test) and is passed to every trial function; nothing is cached at module
level. It holds no run state: a value memoised here is a pure function of its key (a
parsed scenario file, a behaviour with other communication parameters, a parsed IR
module), so sharing it never changes a result.
"""

from __future__ import annotations

from collections.abc import Callable, Hashable
from typing import TYPE_CHECKING, Any, TypeVar

if TYPE_CHECKING:
    from runtime.engine import RuleBook
    from runtime.sweep.kinds import TrialFn, TrialKind

T = TypeVar("T")


class TrialContext:
    """Per-worker shared values: a :class:`runtime.engine.RuleBook`, the resolved trial
    functions, parsed IR modules by digest, and a bounded memo of derived values."""

    #: memo entries kept before it starts afresh (memory stays bounded)
    LIMIT = 512

    def __init__(self) -> None:
        self._rulebook: RuleBook | None = None
        self._fns: dict[str, TrialFn] = {}  # target -> function
        self._modules: dict[str, Any] = {}
        self._memo: dict[Hashable, tuple[Any, Any]] = {}

    @property
    def rulebook(self) -> RuleBook:
        """The RuleBook every simulation of this worker compiles its rules into."""
        if self._rulebook is None:
            from runtime.engine import RuleBook

            self._rulebook = RuleBook()
        return self._rulebook

    def trial_fn(self, kind: TrialKind) -> TrialFn:
        """The kind's trial function (imported once per context)."""
        fn = self._fns.get(kind.target)
        if fn is None:
            fn = self._fns[kind.target] = kind.resolve()
        return fn

    def module(self, digest: str, text: str) -> Any:
        """The ``ir.Module`` of IR JSON ``text`` (parsed once per digest)."""
        mod = self._modules.get(digest)
        if mod is None:
            from relbeh_dsl.ir import Module

            if len(self._modules) >= self.LIMIT:
                self._modules.clear()
            mod = self._modules[digest] = Module.model_validate_json(text)
        return mod

    def memo(self, key: Hashable, make: Callable[[], T], anchor: object = None) -> T:
        """``make()``, computed once per ``key``. ``anchor`` is an object the value derives
        from, kept alive with it and checked by identity (so a key holding ``id(anchor)``
        can never match a different object that reused the id)."""
        hit = self._memo.get(key)
        if hit is not None and hit[0] is anchor:
            return hit[1]
        if len(self._memo) >= self.LIMIT:
            self._memo.clear()
        value = make()
        self._memo[key] = (anchor, value)
        return value
