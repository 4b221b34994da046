"""Traced programs kept on disk: a warm start does no tracing.

JAX's persistent compilation cache (set up in ``flexlink/__init__.py``) keeps the *compiled*
programs, but every new process still traces the Python code of a step into a jaxpr and
lowers it before the cache can answer: 2–4 s for the step chunk and the initial state of a
small model, the bulk of a warm `flexlink run`'s start-up. A function decorated with
:func:`stored` is exported once per program structure (`jax.export`: the lowered StableHLO and
its calling convention, serialized) into ``<compilation cache>/flexlink-programs/``; a later
process with the same structure loads it (milliseconds) and calls it, and the compilation
cache then supplies the executable.

**The key** of a program is a SHA-256 over: the function's name, flexlink's source files, the
versions of jax and jaxlib, the backend, the pytree structure of the arguments with every
static (non-array) leaf and static field (e.g. the `Topology`, integrator settings,
`n_blocks`), the shape and dtype of every array leaf, and the source files of all code from
outside flexlink that the program can run: the modules of every class met in the arguments
(a user's drive law, element family or joint type) and of every class registered with
`register_joint`/`register_family` (`note_code`). Code without a source file (a class typed
into a notebook) makes its programs unstored. Array *values* (the model's
parameters, the state, dt) are arguments of the program, so a new dt, run length or parameter
value reuses it. A structure whose text names a Python object by address (``... at 0x...``: a
user's function in a drive law or load) has no stable key and is never stored: it runs as a
plain `eqx.filter_jit`, as it does under an outer transformation (tracers among the arguments)
or with ``FLEXLINK_STORED_PROGRAMS=0``.

**Histories in blocks.** A results program maps over the saved states (``stored(name,
states=(...))`` names its history arguments, whose leading axis is the saved state): it is
stored and called for blocks of `STATE_BLOCK` states (the last block padded with its last
state, the padding dropped from the outputs), so one program serves every run length and
save interval, instead of one per number of saved states.

**Compile options.** ``stored(name, options=f)``: f(the bound arguments) gives XLA compile
options for that call's program (or None). The vmapped batch programs (the step chunk and the
initial state of a sweep) use `batch_options`: YNNPACK fusions off. jaxlib 0.10 hands the
small batched products and reductions of a vmapped step to YNNPACK, which made the benchmark
batches 2–3× slower. The unbatched programs (single runs, reverse gradients) keep XLA's
defaults: there YNNPACK made no difference beyond the noise (`benchmarks/xla_flags.py`), and a
setting measured to help only batches is applied only to them. A jaxlib without the
option compiles without it; ``FLEXLINK_XLA_FLAGS=xla`` or the user's own
``--xla_cpu_experimental_ynn_fusion_type`` in XLA_FLAGS keeps XLA's defaults everywhere. A
program that is not stored (the plain `eqx.filter_jit`) is compiled with XLA's defaults.

Writes are atomic (temporary file + rename), so a killed process or two processes at once
never leave a half-written program. A program file that cannot be read is ignored and
rewritten.
"""
from __future__ import annotations

import functools
import hashlib
import inspect
import logging
import os
import pickle
from pathlib import Path
from typing import Any, Callable

import equinox as eqx
import jax
import numpy as np
import jax.monitoring

from .runtime import register_program_cache, write_atomic
from .xla_options import LEGACY_EMITTERS, YNN_OFF, base_options, batch_options  # noqa: F401

log = logging.getLogger("flexlink")

_MISS = object()
# recorded (jax.monitoring.record_event, fun_name=the program's name) each time a stored
# program is loaded from disk instead of traced: with jax's trace events, the count of the
# programs a process had to build
LOAD_EVENT = "/flexlink/stored_program_loaded"
STATE_BLOCK = 128   # saved states per call of a results program (module doc)
_SOURCE_HASH: str | None = None
_NOTED: set = set()          # classes from outside flexlink registered as joint types/families
_FILE_HASHES: dict = {}      # (path, mtime, size) → sha256 of a foreign module's source
_OWN = __name__.rsplit(".", 1)[0]
_SAFE_MODULES = ("builtins", "numpy", "jax", "jaxlib", "equinox", "pydantic", "typing",
                 "collections", "dataclasses", "enum", "functools")


def program_dir() -> Path | None:
    """The folder of stored programs (inside JAX's compilation cache folder), or None when
    the compilation cache is off or ``FLEXLINK_STORED_PROGRAMS=0``."""
    if os.environ.get("FLEXLINK_STORED_PROGRAMS", "1").lower() in ("0", "off", "no"):
        return None
    root = jax.config.jax_compilation_cache_dir
    return Path(root) / "flexlink-programs" if root else None


def source_hash() -> str:
    """SHA-256 of flexlink's Python source files (computed once per process): a stored
    program belongs to exactly the code that traced it."""
    global _SOURCE_HASH
    if _SOURCE_HASH is None:
        h = hashlib.sha256()
        root = Path(__file__).parent
        for p in sorted(root.rglob("*.py")):
            h.update(str(p.relative_to(root)).encode())
            h.update(p.read_bytes())
        _SOURCE_HASH = h.hexdigest()
    return _SOURCE_HASH


def note_code(cls: type) -> None:
    """Record that programs may run the code of `cls` (a registered joint type or element
    family): its module's source becomes part of every program key (module doc)."""
    _NOTED.add(cls)


def _class_source_hash(cls: type) -> str | None:
    """sha256 of the source file of the module defining `cls` ('' for flexlink's own code and
    well-known libraries, None when it has none: code typed interactively)."""
    import sys

    top = cls.__module__.split(".")[0]
    if top == _OWN or top in _SAFE_MODULES:
        return ""
    try:
        path = inspect.getsourcefile(cls)
    except (TypeError, OSError):
        path = None
    path = path or getattr(sys.modules.get(cls.__module__), "__file__", None)
    if not path:
        return None
    try:
        st = os.stat(path)
    except OSError:
        return None
    key = (path, st.st_mtime_ns, st.st_size)
    if key not in _FILE_HASHES:
        _FILE_HASHES[key] = hashlib.sha256(Path(path).read_bytes()).hexdigest()
    return _FILE_HASHES[key]


def _classes(obj, out: set, seen: set, depth: int = 0) -> bool:
    """Collect the classes met in `obj` (dataclass/eqx fields, pydantic fields, containers);
    False when a function or other callable object is met (no stable key)."""
    if id(obj) in seen or depth > 40 or obj is None or isinstance(obj, (str, bytes, int, float,
                                                                         complex, bool)):
        return True
    seen.add(id(obj))
    if isinstance(obj, type):
        out.add(obj)
        return True
    if eqx.is_array(obj) or hasattr(obj, "dtype") and hasattr(obj, "shape"):
        return True
    if callable(obj) and not hasattr(obj, "__dataclass_fields__") and not hasattr(
            obj, "model_fields"):
        return False
    out.add(type(obj))
    if isinstance(obj, dict):
        children = list(obj.keys()) + list(obj.values())
    elif isinstance(obj, (tuple, list, set, frozenset)):
        children = list(obj)
    elif hasattr(obj, "__dataclass_fields__"):
        children = [getattr(obj, f, None) for f in obj.__dataclass_fields__]
    elif hasattr(obj, "__dict__"):
        children = list(vars(obj).values())
    else:
        children = []
    return all(_classes(c, out, seen, depth + 1) for c in children)


def code_hash(args) -> str | None:
    """A hash of the source of all non-flexlink code the arguments (and the registered
    classes) bring in (module doc), or None when some of it has no source file or a function
    is among the arguments."""
    classes: set = set(_NOTED)
    if not _classes(args, classes, set()):
        return None
    parts = set()
    for cls in classes:
        h = _class_source_hash(cls)
        if h is None:
            return None
        if h:
            parts.add(f"{cls.__module__}:{h}")
    return ";".join(sorted(parts))


_KEYS: dict = {}             # in-process memo: (name, structure, leaf types) → key


def program_key(name: str, args: tuple) -> str | None:
    """The key of the program `name` called with `args` (module doc), or None when the
    arguments have no stable key (a tracer among them, or an object known only by address)."""
    leaves, treedef = jax.tree_util.tree_flatten(args)
    if any(isinstance(leaf, jax.core.Tracer) for leaf in leaves):
        return None
    try:
        memo = (name, treedef, tuple((x.dtype, x.shape, getattr(x, "weak_type", None))
                                     if eqx.is_array(x) else (type(x), x) for x in leaves),
                len(_NOTED))
        hash(memo)
    except TypeError:
        memo = None
    if memo is not None and memo in _KEYS:
        return _KEYS[memo]
    key = _compute_key(name, args, leaves, treedef)
    if memo is not None:
        _KEYS[memo] = key
    return key


def _compute_key(name, args, leaves, treedef) -> str | None:
    foreign = code_hash(args)
    if foreign is None:
        return None
    parts = [name, source_hash(), jax.__version__, getattr(jax.lib, "__version__", ""),
             jax.default_backend(), foreign, str(treedef)]
    for leaf in leaves:
        if eqx.is_array(leaf):
            parts.append(f"{leaf.dtype}{tuple(leaf.shape)}{getattr(leaf, 'weak_type', '')}")
        else:
            parts.append(f"{type(leaf).__qualname__}:{leaf!r}")
    text = "\x1f".join(parts)
    if " at 0x" in text:
        return None
    return hashlib.sha256(text.encode()).hexdigest()


def _strong(x):
    """A weakly typed jax array as a strongly typed one of the same dtype; others unchanged."""
    if isinstance(x, jax.Array) and not isinstance(x, jax.core.Tracer) and getattr(
            x, "weak_type", False):
        return jax.device_put(np.asarray(x))      # no compilation (jnp.asarray would)
    return x


def _skeleton(tree):
    """`tree` with its array leaves replaced by their index (a picklable stand-in from which
    the output's tree structure is rebuilt)."""
    leaves, treedef = jax.tree_util.tree_flatten(tree)
    return jax.tree_util.tree_unflatten(treedef, list(range(len(leaves))))


class _Compiled:
    """An exported program compiled ahead of time on its first call (`jax.jit(...).lower(
    ...).compile()`): later calls with arrays of the same shapes run the executable directly,
    whether the arrays are fresh or a previous call's (device-committed) outputs; a plain
    `jax.jit` of `Exported.call` would lower and load the program again for those."""

    def __init__(self, exp, options: dict | None = None):
        self.exp = exp
        self.options = options
        self.compiled = None

    def __call__(self, *leaves):
        if self.compiled is None:
            lowered = jax.jit(self.exp.call).lower(*leaves)
            try:
                self.compiled = lowered.compile(compiler_options=self.options)
            except Exception as err:  # noqa: BLE001 - an option this jaxlib does not have
                if not self.options or "compile option" not in str(err):
                    raise
                log.info("compile options %s not taken (%s): XLA's defaults", self.options,
                         err)
                self.compiled = lowered.compile()
        return self.compiled(*leaves)

def _deriving(fn: Callable) -> Callable:
    """fn with each argument that has a `program_entry()` method (a `Model`: its derived
    constants, `flexlink.model.derived`) replaced by its result at the entry, except where
    the function is vmapped over the parameters (batched=True: it does so per variant)."""
    sig = inspect.signature(fn)

    @functools.wraps(fn)
    def run(*args, **kwargs):
        bound = sig.bind(*args, **kwargs)
        if not bound.arguments.get("batched", False):
            for k, v in bound.arguments.items():
                if callable(getattr(v, "program_entry", None)):
                    bound.arguments[k] = v.program_entry()
        return fn(*bound.args, **bound.kwargs)

    return run


class StoredProgram:
    """A function run as a stored, exported program (module doc). Call it as the function;
    ``plain`` is the `eqx.filter_jit` of the function, used where no program can be stored."""

    def __init__(self, fn: Callable, name: str, states: tuple[str, ...] = (),
                 options: Callable[[dict], dict | None] | None = None):
        fn = _deriving(fn)
        self.fn = fn
        self.name = name
        self.states = states
        self.options = options
        self.plain = eqx.filter_jit(fn)
        self._signature = inspect.signature(fn)
        self._loaded: dict[str, Any] = {}
        functools.update_wrapper(self, fn)
        register_program_cache(self.clear)     # released with the other programs

    def clear(self) -> None:
        """Forget the programs loaded in this process (they stay on disk)."""
        self._loaded.clear()

    def __call__(self, *args, **kwargs):
        bound = self._signature.bind(*args, **kwargs)
        bound.apply_defaults()
        # weakly typed scalars (jnp.asarray(0.0)) made strong: the carry a chunk returns is
        # strong, and one program must serve the first chunk and the later ones
        args = jax.tree_util.tree_map(_strong, bound.args)
        folder = program_dir()
        opts = (self.options(bound.arguments) if self.options is not None else None) or \
            base_options()
        if self.states and folder is not None:
            return self._in_blocks(folder, bound, args, opts)
        return self._run(folder, args, opts)

    def _in_blocks(self, folder: Path, bound, args, opts=None):
        """Call the program on blocks of STATE_BLOCK saved states (module doc)."""
        names = list(bound.arguments)
        at = [names.index(k) for k in self.states if bound.arguments.get(k) is not None]
        if any(not eqx.is_array(args[i]) or isinstance(args[i], jax.core.Tracer) for i in at):
            return self._run(None, args, opts)
        n = int(args[at[0]].shape[0])
        if n == 0:
            return self._run(None, args, opts)
        # cut, padded and joined in NumPy on the host: eager jax operations would compile a
        # small program for every new history length
        b, pieces = STATE_BLOCK, []
        hist = {i: np.asarray(args[i]) for i in at}
        for start in range(0, n, b):
            block = list(args)
            for i in at:
                h = hist[i][start:start + b]
                if h.shape[0] < b:   # padded with its last state (valid, finite)
                    h = np.concatenate([h, np.repeat(h[-1:], b - h.shape[0], axis=0)])
                block[i] = h
            out = self._run(folder, tuple(block), opts)
            bad = [x.shape for x in jax.tree_util.tree_leaves(out) if x.shape[:1] != (b,)]
            if bad:
                raise RuntimeError(f"program {self.name!r}: outputs {bad} are not per state")
            pieces.append(out)
        return jax.tree_util.tree_map(lambda *xs: np.concatenate(xs)[:n], *pieces)

    def _run(self, folder: Path | None, args, opts: dict | None = None):
        key = program_key(self.name, args) if folder is not None else None
        if key is None:
            return self.plain(*args)
        prog = self._loaded.get(key, _MISS)
        if prog is _MISS:
            prog = self._load(folder, key, opts) or self._export(folder, key, args, opts)
            self._loaded[key] = prog
        if prog is None:
            return self.plain(*args)
        call, out_tree = prog
        dyn = [x for x in jax.tree_util.tree_leaves(args) if eqx.is_array(x)]
        return jax.tree_util.tree_unflatten(out_tree, call(*dyn))


    def _load(self, folder: Path, key: str, opts: dict | None = None):
        path = folder / f"{key}.bin"
        try:
            blob = path.read_bytes()
            exported_blob, skeleton = pickle.loads(blob)
            exp = jax.export.deserialize(exported_blob)
        except FileNotFoundError:
            return None
        except Exception as err:  # a damaged file: rewritten by the export below
            log.info("stored program %s unreadable (%s): tracing again", path.name, err)
            return None
        jax.monitoring.record_event(LOAD_EVENT, fun_name=self.name)
        return _Compiled(exp, opts), jax.tree_util.tree_structure(skeleton)

    def _export(self, folder: Path, key: str, args, opts: dict | None = None):
        dyn, static = eqx.partition(args, eqx.is_array)
        in_leaves, in_tree = jax.tree_util.tree_flatten(dyn)
        out_holder = {}

        def flat(*leaves):
            out = self.fn(*eqx.combine(jax.tree_util.tree_unflatten(in_tree, leaves), static))
            out_leaves = jax.tree_util.tree_leaves(out)
            if not all(eqx.is_array(x) for x in out_leaves):
                raise TypeError("output with non-array leaves")
            out_holder["skeleton"] = _skeleton(out)
            return out_leaves

        flat.__name__ = flat.__qualname__ = self.name   # its trace is reported under the name

        try:
            exp = jax.export.export(jax.jit(flat))(*in_leaves)
            blob = pickle.dumps((exp.serialize(), out_holder["skeleton"]))
        except Exception as err:  # not exportable (e.g. a host callback): run it plainly
            log.info("program %s not stored (%s)", self.name, err)
            return None
        folder.mkdir(parents=True, exist_ok=True)
        write_atomic(folder / f"{key}.bin", blob)
        return _Compiled(exp, opts), jax.tree_util.tree_structure(out_holder["skeleton"])


def stored(name: str, states: tuple[str, ...] = (),
           options: Callable[[dict], dict | None] | None = None
           ) -> Callable[[Callable], StoredProgram]:
    """Decorator: run the function as a `StoredProgram` named `name` (module doc). The
    function takes pytrees of arrays and static data (as `eqx.filter_jit`) and returns a
    pytree of arrays. `states`: the names of its history arguments (leading axis: the saved
    state; every output then has that leading axis too): it runs in blocks of saved
    states. `options`: {argument name: value} → XLA compile options of that call's program
    (None: XLA's defaults)."""
    def wrap(fn: Callable) -> StoredProgram:
        return StoredProgram(fn, name, states, options)
    return wrap
