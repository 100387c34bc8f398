"""The compiler driver: ``.rb`` text -> checked IR :class:`~relbeh_dsl.ir.Module`.

Stages (each a pure function; none mutates its input)::

    decode -> parse -> build -> (imports, vocabulary) -> merge variants -> lower -> check
           -> the pydantic IR

Lowering and checking work on the plain classes of :mod:`relbeh_dsl.ir_plain`; the
last stage converts the checked module into the frozen pydantic models of
:mod:`relbeh_dsl.ir` (validating it once more). A caller that wants diagnostics only
(``relbeh validate``) passes ``to_ir=False`` and never imports pydantic.

``compile_source`` and ``compile_file`` never raise for bad input: every problem is a
:class:`~relbeh_dsl.diagnostics.Diagnostic`. Only an unreadable path raises
:class:`SourceError`, which the CLI reports with exit status 2.
"""

from __future__ import annotations

import gc
import os
import stat
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path

from relbeh_dsl import ir_plain as plain
from relbeh_dsl import nesting
from relbeh_dsl import syntax as s
from relbeh_dsl.build import build
from relbeh_dsl.check import check_commitment
from relbeh_dsl.diagnostics import Diagnostic, Location, Severity, error, sort_key
from relbeh_dsl.lalr import Tree
from relbeh_dsl.lower import lower_behaviour, lower_organisation, lower_policy
from relbeh_dsl.parse import comments, decode, parse
from relbeh_dsl.resolve import did_you_mean
from relbeh_dsl.variants import merge
from relbeh_dsl.vocabulary import BUILTIN_VOCABULARY, builtin_vocabulary, lower_vocabulary

TYPE_CHECKING = False  # typing is not imported at run time: it costs a cold start
if TYPE_CHECKING:
    from relbeh_dsl import ir


class SourceError(OSError):
    """A path that cannot be read (missing, a directory, no permission, not a regular
    file, too large)."""


#: The largest file read as input (a ``.rb`` source, an import, a scenario, a trace):
#: the biggest shipped file is a few kB and a generated 10,000-line file about 400 kB.
MAX_INPUT_BYTES = 16 * 1024 * 1024

#: Files whose presence marks the root of a project tree (see :func:`project_root`).
PROJECT_MARKERS = (".git", "pyproject.toml", "relbeh.toml")


class CompileResult:
    """What compiling one file gave. ``module``: the pydantic IR (None when the file
    did not parse, or with ``to_ir=False``); ``sources``: file name -> text, for
    rendering diagnostics with their source lines; ``checked``: the checked module in
    the plain classes (None when the file did not parse)."""

    __slots__ = ("checked", "diagnostics", "module", "sources", "syntax")

    def __init__(
        self,
        module: ir.Module | None,
        diagnostics: tuple[Diagnostic, ...],
        sources: dict[str, str] | None = None,
        syntax: s.FileSyn | None = None,
        checked: plain.Module | None = None,
    ) -> None:
        self.module = module
        self.diagnostics = diagnostics
        self.sources: dict[str, str] = {} if sources is None else sources
        self.syntax = syntax
        self.checked = checked

    @property
    def errors(self) -> tuple[Diagnostic, ...]:
        return tuple(d for d in self.diagnostics if d.severity is Severity.ERROR)

    @property
    def ok(self) -> bool:
        return self.checked is not None and not self.errors


class _Unit:
    """What one compiled file offers to files that import it."""

    __slots__ = ("behaviours", "vocabularies")

    def __init__(
        self, behaviours: dict[str, s.BehaviourSyn], vocabularies: dict[str, plain.Vocabulary]
    ) -> None:
        self.behaviours = behaviours
        self.vocabularies = vocabularies


class _Session:
    """One compilation: the files read, the units compiled, the import chain, what was
    found. Imports must resolve inside ``import_root`` (None: anywhere)."""

    __slots__ = ("diags", "import_root", "parse", "sources", "stack", "units")

    def __init__(
        self,
        import_root: Path | None,
        parse: Callable[[str, str], tuple[Tree | None, list[Diagnostic]]],
    ) -> None:
        self.sources: dict[str, str] = {}
        self.units: dict[Path, _Unit] = {}
        self.stack: list[Path] = []
        self.diags: list[Diagnostic] = []
        self.import_root = import_root
        self.parse = parse


def read_source(path: str | Path, limit: int = MAX_INPUT_BYTES) -> bytes:
    """The bytes of the regular file at ``path``, at most ``limit`` of them.

    Raises :class:`SourceError` for anything else: a missing path, a directory, a FIFO
    or device (``/dev/zero`` would never end, a FIFO would block: the file is opened
    non-blocking and checked before a byte is read), a file larger than ``limit``.
    """
    p = Path(path)
    try:
        fd = os.open(p, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
    except FileNotFoundError:
        raise SourceError(f"{path}: no such file") from None
    except IsADirectoryError:
        raise SourceError(f"{path}: is a directory, not a file") from None
    except ValueError:  # a NUL byte in the path (e.g. from an 'import "..."')
        raise SourceError(f"{path!r}: not a valid path") from None
    except OSError as exc:
        raise SourceError(f"{path}: cannot read ({exc.strerror or exc})") from None
    try:
        info = os.fstat(fd)
        if stat.S_ISDIR(info.st_mode):
            raise SourceError(f"{path}: is a directory, not a file")
        if not stat.S_ISREG(info.st_mode):
            raise SourceError(f"{path}: not a regular file (a device, FIFO or socket)")
        if info.st_size > limit:
            raise SourceError(f"{path}: larger than the {_size(limit)} an input may have")
        with os.fdopen(fd, "rb", closefd=False) as fh:
            data = fh.read(limit + 1)
    except SourceError:
        raise
    except OSError as exc:
        raise SourceError(f"{path}: cannot read ({exc.strerror or exc})") from None
    finally:
        os.close(fd)
    if len(data) > limit:  # it grew while we read it
        raise SourceError(f"{path}: larger than the {_size(limit)} an input may have")
    return data


def _size(n: int) -> str:
    return f"{n // (1024 * 1024)} MiB" if n >= 1024 * 1024 else f"{n} bytes"


def project_root(path: str | Path) -> Path:
    """The root of the project tree that the file at ``path`` belongs to.

    It is the nearest directory, from the file's own upwards, that holds one of
    :data:`PROJECT_MARKERS` (a Git checkout, a Python project, or a ``relbeh.toml`` a
    user puts there to mark one); a file with none above it is a project of its own
    directory. Imports may not leave this tree unless the caller allows it.
    """
    try:
        start = Path(path).resolve().parent
    except (OSError, RuntimeError, ValueError):
        start = Path(path).absolute().parent
    for d in (start, *start.parents):
        if any((d / m).exists() for m in PROJECT_MARKERS):
            return d
    return start


def compile_file(
    path: str | Path,
    *,
    imports_anywhere: bool = False,
    pause_gc: bool = False,
    to_ir: bool = True,
) -> CompileResult:
    """Compile the file at ``path``; raises :class:`SourceError` if it cannot be read.

    Its imports must stay inside its :func:`project_root` unless ``imports_anywhere``.
    ``pause_gc``, ``to_ir``: see :func:`compile_source`.
    """
    data = read_source(path)
    try:
        base = Path(path).resolve().parent
    except (OSError, RuntimeError) as exc:  # a symlink loop
        raise SourceError(f"{path}: cannot resolve ({exc})") from None
    root = None if imports_anywhere else project_root(path)
    return compile_bytes(
        data, str(path), base_dir=base, import_root=root, pause_gc=pause_gc, to_ir=to_ir
    )


def compile_bytes(
    data: bytes,
    file: str,
    base_dir: Path | None = None,
    import_root: Path | None = None,
    *,
    pause_gc: bool = False,
    to_ir: bool = True,
) -> CompileResult:
    text, diags = decode(data, file)
    if text is None:
        return CompileResult(None, tuple(diags), {})
    return compile_source(
        text, file, base_dir=base_dir, import_root=import_root, pause_gc=pause_gc, to_ir=to_ir
    )


def compile_source(
    text: str,
    file: str = "<string>",
    base_dir: Path | None = None,
    import_root: Path | None = None,
    *,
    pause_gc: bool = False,
    parser: Callable[[str, str], tuple[Tree | None, list[Diagnostic]]] | None = None,
    to_ir: bool = True,
) -> CompileResult:
    """Compile ``.rb`` source text. ``base_dir`` resolves ``import`` paths; when
    ``import_root`` is given, an import resolving outside it is an error (RB012).
    ``parser`` replaces :func:`relbeh_dsl.parse.parse` for this file and its imports
    (an :class:`relbeh_dsl.incremental.ItemParser` for an editor's repeated compiles).

    ``pause_gc``: pause the process's cyclic garbage collector while compiling (see
    :func:`_no_gc`). The collector is the process's, so only its owner should ask: the
    command line does; a library caller's process is left as it is.

    ``to_ir``: give the result's ``module`` as the pydantic IR. False leaves it None
    and skips importing pydantic: the diagnostics, ``ok`` and ``checked`` (the same
    module in the plain classes) are the same either way."""
    if not pause_gc:
        return _compile_source(text, file, base_dir, import_root, parser or parse, to_ir)
    with _no_gc():
        return _compile_source(text, file, base_dir, import_root, parser or parse, to_ir)


@contextmanager
def _no_gc() -> Iterator[None]:
    """Pause the cyclic garbage collector while compiling.

    The compiler's trees hold no reference cycles (reference counting frees them), but
    it allocates many objects, and the collections that triggers rescan an ever larger
    heap: measured, a 10,000-line file took twice as long (superlinear) with the
    collector running. The previous state is restored, so callers see no change.
    """
    was_enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was_enabled:
            gc.enable()


def _compile_source(
    text: str,
    file: str,
    base_dir: Path | None,
    import_root: Path | None,
    parser: Callable[[str, str], tuple[Tree | None, list[Diagnostic]]],
    to_ir: bool,
) -> CompileResult:
    session = _Session(import_root=import_root, parse=parser)
    try:  # the key an import of this very file resolves to
        key = Path(file).resolve()
    except (ValueError, OSError, RuntimeError):
        key = Path(file)
    checked, syn = _compile(text, file, base_dir or Path.cwd(), session, key)
    diags = tuple(sorted(_dedupe(session.diags), key=sort_key))
    module = to_pydantic(checked) if to_ir and checked is not None else None
    return CompileResult(module, diags, session.sources, syn, checked)


def to_pydantic(checked: plain.Module) -> ir.Module:
    """The checked module in the frozen pydantic models of :mod:`relbeh_dsl.ir`.

    The plain classes have the same fields as the models (``relbeh_dsl.generate``
    keeps them so), so pydantic reads them by attribute and validates every value."""
    from relbeh_dsl import ir

    return ir.Module.model_validate(checked, from_attributes=True)


def _dedupe(diags: list[Diagnostic]) -> list[Diagnostic]:
    seen = set()
    out = []
    for d in diags:
        key = (d.code, d.file, d.location, d.message)
        if key not in seen:
            seen.add(key)
            out.append(d)
    return out


def _compile(
    text: str, file: str, base_dir: Path, session: _Session, key: Path
) -> tuple[plain.Module | None, s.FileSyn | None]:
    session.sources[file] = text
    tree, diags = session.parse(text, file)
    session.diags += diags
    if tree is None:
        return None, None
    syn, diags = build(tree, file, comments(text))
    session.diags += diags
    if not syn.items and not diags:
        session.diags.append(
            error(
                "RB006",
                "the file is empty: it declares no behaviour, vocabulary or individual policy",
                file,
                Location.point(1, 1),
                "help: start with e.g. 'behaviour pass { ... }'",
            )
        )

    available_b: dict[str, s.BehaviourSyn] = {}
    available_v: dict[str, plain.Vocabulary] = {BUILTIN_VOCABULARY: builtin_vocabulary()}
    session.stack.append(key)
    for imp in syn.of(s.ImportSyn):
        unit = _import(imp, file, base_dir, session)
        if unit is not None:
            available_b.update(unit.behaviours)
            available_v.update(unit.vocabularies)
    session.stack.pop()

    own_v: dict[str, plain.Vocabulary] = {}
    for vsyn in syn.of(s.VocabularySyn):
        if vsyn.name.text in own_v or vsyn.name.text == BUILTIN_VOCABULARY:
            session.diags.append(
                error(
                    "RB120", f"vocabulary '{vsyn.name.text}' is declared twice", file, vsyn.name.loc
                )
            )
            continue
        base = None
        if vsyn.base is not None:
            base = own_v.get(vsyn.base.text) or available_v.get(vsyn.base.text)
            if base is None:
                session.diags.append(
                    error(
                        "RB109",
                        f"unknown vocabulary '{vsyn.base.text}'",
                        file,
                        vsyn.base.loc,
                        *did_you_mean(vsyn.base.text, [*own_v, *available_v]),
                    )
                )
                # go on as if it extended the built-in one, so that each use of a
                # built-in name is not reported as unknown too
                base = builtin_vocabulary()
        vocab, diags = lower_vocabulary(vsyn, base, file)
        session.diags += diags
        own_v[vocab.name] = vocab
    available_v.update(own_v)
    vocabulary = _select_vocabulary(syn, own_v, available_v, file, session)

    commitments: list[plain.Commitment] = []
    effective: dict[str, s.BehaviourSyn] = {}
    for b in syn.of(s.BehaviourSyn):
        if b.name.text in effective:
            session.diags.append(
                error("RB120", f"behaviour '{b.name.text}' is defined twice", file, b.name.loc)
            )
            continue
        eff = b
        if b.base is not None:
            parent = effective.get(b.base.text) or available_b.get(b.base.text)
            if parent is None:
                session.diags.append(
                    error(
                        "RB108",
                        f"unknown base behaviour '{b.base.text}'",
                        file,
                        b.base.loc,
                        *did_you_mean(b.base.text, [*effective, *available_b]),
                        "help: import the file that defines it, e.g. 'import \"pass.rb\"'",
                    )
                )
                continue
            eff = merge(parent, b)
        effective[b.name.text] = eff
        commitment, diags = lower_behaviour(eff, vocabulary, file)
        session.diags += diags
        if not any(d.severity is Severity.ERROR for d in diags):
            where = {p.key.dotted: p.loc for p in eff.params or ()}
            session.diags += check_commitment(commitment, file, vocabulary, where)
        commitments.append(commitment)

    if any(cell.commit for c in commitments for cell in c.table):  # IR 1.3
        commitments, diags = nesting.resolve(
            commitments,
            effective,
            lambda name: _lower_imported(available_b.get(name), vocabulary, file),
            tuple(available_b),
            file,
        )
        session.diags += diags

    policies: list[plain.IndividualPolicy] = []
    for p in syn.of(s.PolicySyn):
        if any(x.player_role == p.player_role.text for x in policies):
            session.diags.append(
                error(
                    "RB120",
                    f"player role '{p.player_role.text}' has two individual policies",
                    file,
                    p.player_role.loc,
                )
            )
            continue
        policy, diags = lower_policy(p, vocabulary, file)
        session.diags += diags
        policies.append(policy)

    organisation: tuple[plain.RoleChoice, ...] = ()
    for i, o in enumerate(syn.of(s.OrganisationSyn)):
        if i:
            session.diags.append(
                error("RB120", "the organisational layer is declared twice", file, o.loc)
            )
            continue
        organisation, diags = lower_organisation(o, vocabulary, file)
        session.diags += diags

    session.units[key] = _Unit(effective, own_v)
    module = plain.Module(
        source=file,
        vocabulary=vocabulary,
        commitments=tuple(commitments),
        policies=tuple(policies),
        organisation=organisation,
    )
    return module, syn


def _lower_imported(
    syn: s.BehaviourSyn | None, vocabulary: plain.Vocabulary, file: str
) -> plain.Commitment | None:
    """An imported behaviour a nested cell runs, lowered against this file's vocabulary
    (as a variant's base is); its own file reported its diagnostics."""
    if syn is None:
        return None
    return lower_behaviour(syn, vocabulary, file)[0]


def _select_vocabulary(
    syn: s.FileSyn,
    own: dict[str, plain.Vocabulary],
    available: dict[str, plain.Vocabulary],
    file: str,
    session: _Session,
) -> plain.Vocabulary:
    uses = syn.of(s.UseSyn)
    for extra in uses[1:]:
        session.diags.append(
            error("RB126", "a file selects one vocabulary; 'use' is written twice", file, extra.loc)
        )
    if uses:
        name = uses[0].name
        if name.text in available:
            return available[name.text]
        session.diags.append(
            error(
                "RB109",
                f"unknown vocabulary '{name.text}'",
                file,
                name.loc,
                *did_you_mean(name.text, list(available)),
            )
        )
        return builtin_vocabulary()
    if len(own) == 1:
        return next(iter(own.values()))
    return builtin_vocabulary()


#: Deepest chain of imports (a imports b imports c ...). Each level recurses through
#: the compiler, so an absurd chain must stop with a diagnostic, not a RecursionError.
MAX_IMPORT_DEPTH = 64


def _import(imp: s.ImportSyn, file: str, base_dir: Path, session: _Session) -> _Unit | None:
    if len(session.stack) >= MAX_IMPORT_DEPTH:
        session.diags.append(
            error(
                "RB010",
                f"cannot import '{imp.path}': imports nested deeper than {MAX_IMPORT_DEPTH} files",
                file,
                imp.loc,
            )
        )
        return None
    if not imp.path.endswith(".rb"):
        session.diags.append(
            error(
                "RB010",
                f"cannot import '{imp.path}': only .rb files can be imported",
                file,
                imp.loc,
            )
        )
        return None
    try:
        target = (base_dir / imp.path).resolve()
    except (ValueError, OSError, RuntimeError) as exc:  # a NUL byte, a symlink loop
        reason = "a symlink loop" if isinstance(exc, RuntimeError) else str(exc)
        session.diags.append(error("RB010", f"cannot import '{imp.path}': {reason}", file, imp.loc))
        return None
    root = session.import_root
    if root is not None and not target.is_relative_to(root):
        session.diags.append(
            error(
                "RB012",
                f"'{imp.path}' is outside the project tree {root}",
                file,
                imp.loc,
                "help: the project tree is the nearest directory above the importing file "
                "holding .git, pyproject.toml or relbeh.toml; pass --imports-anywhere "
                "to allow imports from elsewhere",
            )
        )
        return None
    if target in session.stack:
        chain = " -> ".join(p.name for p in [*session.stack, target])
        session.diags.append(error("RB011", f"import cycle: {chain}", file, imp.loc))
        return None
    if target in session.units:
        return session.units[target]
    try:
        data = read_source(target)
    except SourceError as exc:
        reason = str(exc).rsplit(": ", 1)[-1]
        session.diags.append(error("RB010", f"cannot import '{imp.path}': {reason}", file, imp.loc))
        return None
    shown = os.path.normpath(Path(file).parent / imp.path) if file != "<string>" else imp.path
    text, diags = decode(data, shown)
    session.diags += diags
    if text is None:
        return None
    before = len([d for d in session.diags if d.severity is Severity.ERROR])
    _compile(text, shown, target.parent, session, target)
    after = len([d for d in session.diags if d.severity is Severity.ERROR])
    if after > before:
        session.diags.append(
            error("RB010", f"imported file '{imp.path}' has errors", file, imp.loc)
        )
    return session.units.get(target)
