"""Every diagnostic code, in one place: code -> (severity, what it means).

:func:`relbeh_dsl.diagnostics.error` and :func:`~relbeh_dsl.diagnostics.warning` accept
only a code listed here, with its severity; ``docs/diagnostics.md`` explains each one
(with an example) and ``tests/compiler/test_compiler_diagnostics_table.py`` keeps the
two, and the codes the source emits, the same.

Ranges: ``RB0xx`` input and files, ``RB10x`` unknown names, ``RB12x`` duplicates and
reserved names, ``RB13x`` the lookup table, ``RB14x`` arity and types, ``RB15x`` units,
``RB16x`` the state graph, ``RB17x`` rules (phases, barriers, priority), ``RB18x`` communication parameters,
``RB19x`` roles, ``RB6xx`` the protocol verifier (``relbeh check``).
"""

from __future__ import annotations

from types import MappingProxyType

ERROR = "error"
WARNING = "warning"

#: code -> (severity, one line on what it means); read-only
CODES = MappingProxyType(
    {
        "RB000": (ERROR, "A path named on the command line cannot be read or written"),
        "RB001": (ERROR, "Syntax error: a token the grammar does not allow here"),
        "RB002": (ERROR, "Syntax error: a character that starts no token"),
        "RB003": (ERROR, "Syntax error: the file ends inside a construct"),
        "RB004": (ERROR, "Not a .rb text file"),
        "RB005": (ERROR, "A condition nested deeper than 100 levels (parentheses or not)"),
        "RB006": (ERROR, "The file declares nothing"),
        "RB010": (
            ERROR,
            "An import cannot be read, or the imported file has errors",
        ),
        "RB011": (ERROR, "Import cycle"),
        "RB012": (ERROR, "An import resolves outside the project tree (needs --imports-anywhere)"),
        "RB100": (ERROR, "Unknown name (a value, a type), or a name used where it has no meaning"),
        "RB101": (ERROR, "Unknown commitment role (me == x, x.state)"),
        "RB102": (
            ERROR,
            "Unknown state (in after, a switch rule, <role>.state == x), or a tiebreak ...",
        ),
        "RB103": (
            ERROR,
            "Unknown primitive (in the table, a policy, behaviour == x, succeeded(x))",
        ),
        "RB104": (ERROR, "Unknown predicate in a condition"),
        "RB105": (ERROR, "Unknown player role (player_role == x, individual x)"),
        "RB106": (ERROR, "Unknown heuristic in request to x"),
        "RB107": (ERROR, "Unknown communication parameter in params"),
        "RB108": (ERROR, "extends names a behaviour that is neither defined above nor imported"),
        "RB109": (ERROR, "use or vocabulary ... extends names an unknown vocabulary"),
        "RB120": (ERROR, "Something given twice"),
        "RB121": (ERROR, "A reserved name declared"),
        "RB122": (ERROR, "A predicate defined by = (a macro) declares parameters"),
        "RB123": (ERROR, "A predicate defined in terms of itself, directly or through others"),
        "RB124": (ERROR, "A fixed state (request, accept, done, failed) declared in loop"),
        "RB125": (ERROR, "to on an accept rule"),
        "RB126": (ERROR, "use written twice"),
        "RB130": (
            ERROR,
            "The lookup table is missing, or has no cell for a role in a Loop state ...",
        ),
        "RB131": (ERROR, "A table column for something that is not a Loop state"),
        "RB132": (ERROR, "A table row for something that is not a role"),
        "RB133": (ERROR, "A table row with more or fewer cells than the header has columns"),
        "RB134": (ERROR, "A nested cell runs an unknown commitment"),
        "RB135": (
            ERROR,
            "A nested cell's binding names an inner role that does not exist, twice, or not at all",
        ),
        "RB136": (
            ERROR,
            "A nested cell's binding names an unknown or twice-bound outer role, or its column disagrees",
        ),
        "RB137": (ERROR, "Commitments nested in a cycle, or deeper than 8"),
        "RB138": (ERROR, "A role set bound in a nested cell is not a fixed-size set bound to one"),
        "RB140": (ERROR, "Wrong number of arguments to a primitive, predicate, point, age, ..."),
        "RB141": (ERROR, "An argument of the wrong type"),
        "RB142": (ERROR, "Not a condition"),
        "RB150": (ERROR, "Unknown unit suffix (units"),
        "RB151": (ERROR, "Unit mismatch"),
        "RB152": (ERROR, "An impossible comparison"),
        "RB153": (ERROR, "A number out of range (larger than 1e9 as written, or infinite)"),
        "RB160": (
            ERROR,
            "A Loop state no switch rule can reach from request, or no rule leads to done",
        ),
        "RB161": (ERROR, "A Loop state from which neither done nor failed can be reached"),
        "RB162": (
            ERROR,
            "The declared forward states form a cycle (the help names the 'again' declaration)",
        ),
        "RB163": (ERROR, "A switch rule into request or accept"),
        "RB164": (ERROR, "A switch rule x from y where x is not declared after (or again after) y"),
        "RB165": (
            ERROR,
            "Parallel alternatives that do not exclude each other (one after the other, ...",
        ),
        "RB166": (ERROR, "A Loop state after request, done or failed"),
        "RB167": (ERROR, "A behaviour without Loop states"),
        "RB168": (
            ERROR,
            "A behaviour without a request rule (it can never start) or without an accept ...",
        ),
        "RB169": (ERROR, "An individual policy that lists no primitive"),
        "RB170": (ERROR, "A rule that can never fire"),
        "RB171": (WARNING, "Thesis §9.1.1 caveat"),
        "RB172": (ERROR, "A wrong 'again' declaration (a repeatable phase)"),
        "RB173": (ERROR, "A barrier (all C) where it has no meaning"),
        "RB174": (ERROR, "A rule priority that is not a whole number from 0 to 1000"),
        "RB175": (WARNING, "A request rule that robots of more than one role can satisfy"),
        "RB180": (ERROR, "contact.timeout does not exceed contact.repeat (thesis §5.4)"),
        "RB181": (
            ERROR,
            "A communication parameter that is negative, zero where it must be positive ...",
        ),
        "RB190": (ERROR, "A commitment with fewer than two roles"),
        "RB191": (ERROR, "The initiator is not one of the roles"),
        "RB192": (ERROR, "A behaviour that declares no roles or no initiator"),
        "RB193": (ERROR, "A role set's bounds are wrong (zero, or minimum above maximum)"),
        "RB194": (ERROR, "A role set larger than the cap"),
        "RB195": (ERROR, "The initiator is a role set"),
        "RB196": (ERROR, "A quantifier over a role that is not a set, or a set without one"),
        "RB601": (ERROR, "relbeh check"),
        "RB602": (ERROR, "relbeh check"),
        "RB603": (ERROR, "relbeh check"),
        "RB604": (ERROR, "relbeh check"),
        "RB605": (ERROR, "relbeh check"),
        "RB606": (ERROR, "relbeh check"),
        "RB607": (ERROR, "relbeh check"),
        "RB608": (ERROR, "relbeh check"),
        "RB609": (ERROR, "relbeh check"),
        "RB610": (WARNING, "relbeh check"),
        "RB611": (ERROR, "relbeh check"),
        "RB612": (ERROR, "relbeh check"),
    }
)
