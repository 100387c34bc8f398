"""The organisational and individual layers (§3.2, §5.6) and the primitive lifecycle.

* Organisational: a robot's player role is fixed by the scenario, or chosen each tick by
  the first :class:`RoleRule` whose condition holds (falling back to the fixed role).
* Individual: in the Loop phase of a commitment the table cell for (role, state) picks the
  primitive (Table 4.2); otherwise — setup, end, no commitment, or a "—" cell — the
  robot's individual policy for its player role picks the first entry whose condition
  holds (the hierarchical list of Fig 5.1). Nothing holding means no primitive.
* Lifecycle (py_trees' convention): ``initialise`` when a primitive is selected,
  ``update -> Status`` every tick, ``terminate`` once when it ends (success/failure) or is
  deselected (``INVALID``). A primitive that ended and is still selected next tick is
  started afresh (a new instance from the world).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from runtime.commitment import Relational
from runtime.conditions import Cond, ConditionCompiler, Ctx
from runtime.stack import Stack
from runtime.world import FAILURE, INVALID, RUNNING, SUCCESS, Primitive, Status, World

if TYPE_CHECKING:
    from relbeh_dsl import ir

_STATUS = {
    RUNNING: "running",
    SUCCESS: "success",
    FAILURE: "failure",
    INVALID: "invalid",
}


@dataclass(frozen=True)
class RoleRule:
    """Organisational layer rule: take ``player_role`` when ``condition`` holds."""

    player_role: str
    condition: ir.Condition


class Organisation:
    """Chooses the player role each tick (compiled once)."""

    __slots__ = ("fixed", "rules")

    def __init__(self, fixed: str, rules: Sequence[RoleRule], comp: ConditionCompiler) -> None:
        self.fixed = fixed
        self.rules = tuple((r.player_role, comp.condition(r.condition)) for r in rules)

    def choose(self, ctx: Ctx) -> str:
        for pr, f in self.rules:
            if f(ctx):
                return pr
        return self.fixed


class Individual:
    """Primitive selection for one robot: table cell in the Loop phase, else policy."""

    __slots__ = ("policies",)

    def __init__(self, policies: Sequence[ir.IndividualPolicy], comp: ConditionCompiler) -> None:
        self.policies: dict[str, tuple[tuple[ir.PrimitiveCall, Cond], ...]] = {}
        for p in policies:
            if p.player_role not in self.policies:
                self.policies[p.player_role] = tuple(
                    (e.primitive, comp.condition(e.condition)) for e in p.entries
                )

    def select(self, ctx: Ctx, rel: Relational | Stack) -> ir.PrimitiveCall | None:
        cc = rel.cur
        role = ctx.role
        if cc is not None and role is not None and ctx.state in cc.loop_states:
            call = cc.cells.get((role, ctx.state))
            if call is not None:
                return call
        entries = self.policies.get(ctx.player_role)  # type: ignore[arg-type]
        if entries:
            for call, f in entries:
                if f(ctx):
                    return call
        return None


class Runner:
    """The primitive lifecycle of one robot; mirrors name and status into the ctx."""

    __slots__ = ("_ended", "bb", "call", "ctx", "inst", "robot", "status", "world")

    def __init__(self, robot: str, world: World, bb: Any, ctx: Ctx) -> None:
        self.robot = robot
        self.world = world
        self.bb = bb
        self.ctx = ctx
        self.call: ir.PrimitiveCall | None = None
        self.inst: Primitive | None = None
        self.status = INVALID
        self._ended = False

    def step(self, call: ir.PrimitiveCall | None, now: float) -> Status:
        """Select ``call`` (None: nothing), run one update, return its status."""
        cur = self.call
        if call is not cur and call != cur:
            self.stop()
            self.call = call
            if call is None:
                self.ctx.primitive = None
                return self.status
            self._start(call)
        elif call is None:
            return self.status
        elif self._ended:
            self._start(call)
        inst = self.inst
        assert inst is not None
        st = inst.update(now)
        self.status = st
        self.ctx.status = _STATUS[st]
        if st is SUCCESS or st is FAILURE:
            inst.terminate(st)
            self._ended = True
        return st

    def _start(self, call: ir.PrimitiveCall) -> None:
        inst = self.world.make_primitive(self.robot, call, self.bb)
        inst.initialise()
        self.inst = inst
        self._ended = False
        self.status = INVALID
        self.ctx.primitive = call.name
        self.ctx.status = "invalid"

    def stop(self) -> None:
        """Terminate the running primitive (deselected or robot down)."""
        if self.inst is not None and not self._ended:
            self.inst.terminate(INVALID)
        self.inst = None
        self.call = None
        self._ended = False
        self.status = INVALID
        self.ctx.primitive = None
        self.ctx.status = "invalid"
