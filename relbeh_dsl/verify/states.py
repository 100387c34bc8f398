"""The states of the joint model (:mod:`.team`): one robot's local state, one channel,
a decoded joint state. Fields are described in :mod:`.team`'s module doc."""

from __future__ import annotations

from typing import NamedTuple, TypedDict

#: the stale-role mask of a lost contact sits above the option flags
STALE_SHIFT = 8
#: how robots are named in traces of more than two roles (A: the initiator)
LABELS = "ABCDEFGHIJKLMNOPQRSTUVWXYZ"


class Local(NamedTuple):
    """One robot's local state (fields as in the module doc). Fields that cannot matter
    in a state are canonical, so equal behaviour is one state."""

    st: int  # commitment state index, IDLE, or Q_DONE / Q_FAILED / Q_NONE (left)
    role: int  # role index held, -1: none
    kn: tuple[int, ...]  # per role: the state last heard (NONE: never)
    hd: tuple[int, ...]  # per role: age in ticks of that message's send stamp
    sent: int  # ticks since the last send (saturating at contact.repeat)
    rep: int  # repeat counter
    aux: int  # age of a pending request (idle acceptor) or of the own request
    bind: tuple[int, ...]  # per role: the robot believed to fill it (-1: unknown)
    order: tuple[int, ...]  # roles in the order first heard
    to: int  # the addressee of a pending request (-1: broadcast)
    pend: tuple[int, ...] | None  # roles shown by the request an idle acceptor heard
    cool: int  # ticks since a superseded robot left (saturating at minTimeDiff)
    # repeatable phases and barriers (IR 1.2; only for a commitment that has them):
    ph: int = 0  # my phase, modulo 4
    kph: tuple[int, ...] = ()  # per role: the phase last heard (0 for an end state)
    lat: int = 0  # my barrier latches
    kb: tuple[int, ...] = ()  # per role: the latches last heard (canonical, see below)
    #: the instance's age (ticks since its first request) when the pending request was
    #: sent: an acceptor forgets it once ``aux + since`` passes request.timeout
    since: int = 0


class LocalExt(TypedDict, total=False):
    """:class:`Local`'s phase and barrier fields, as keywords (all or none of them)."""

    ph: int
    kph: tuple[int, ...]
    lat: int
    kb: tuple[int, ...]


class Channel(NamedTuple):
    """One directed channel: message ids (-1: empty) and the run of losses."""

    inflight: int  # sent last tick
    late: int  # held back one tick (--dup / --reorder)
    lost: int  # consecutive losses so far


class Joint(NamedTuple):
    """A decoded joint state."""

    locs: tuple[Local, ...]  # per robot
    chans: tuple[Channel, ...]  # per channel of :attr:`TeamModel.channels`
    crashed: int  # 1 + the crashed robot, 0: none
    alone: tuple[int, ...]  # per robot: ticks committed since another left or crashed
