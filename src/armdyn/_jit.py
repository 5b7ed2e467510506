"""``kernel(signature)``: an eagerly typed numba kernel that compiles on first use, and a disk
cache of compiled kernels that cannot go stale.

The public kernels have explicit signatures (C-contiguous float64 arrays), so numba never
compiles a new specialisation for some other input type at run time: a list or an int array
raises TypeError at once and the caller takes its checked path. Compiling them all at import
would cost every process the whole set; this wrapper compiles (or loads from the on-disk
cache) each kernel the first time it is called, then puts the compiled dispatcher in its
module's namespace so later calls go to it directly.

The cache. numba's ``cache=True`` keys a cached kernel on the source of the file that defines
it only, while armdyn's kernels inline helpers from other files (``kinematics/_spatial.py``,
``dynamics/rnea.py``, …): editing such a helper would keep running the old machine code.
Importing this module registers a cache locator for every numba function defined in the
armdyn package whose source stamp is a hash over the function's file AND every armdyn module
that file imports, followed transitively (:func:`source_stamp`). Edit any of them and each
kernel that could have inlined the edit is recompiled on its next use; nothing has to be
deleted by hand. The first compilation in a process that misses the cache prints one notice
on stderr (:func:`compile_notice`).
"""

from __future__ import annotations

import ast
import gc
import hashlib
import os
import pickle
import subprocess
import sys
import time
from contextlib import contextmanager
from functools import lru_cache
from pathlib import Path
from typing import Any, Callable, Iterator

from numba import njit
from numba.core import caching
from numba.core.errors import NumbaNotImplementedError, NumbaValueError

PACKAGE_DIR = Path(__file__).resolve().parent

#: what calling a kernel with arguments its signature does not take raises, for the callers that
#: try the kernel first and fall back to their checked path: TypeError (no matching definition)
#: or ValueError, and up to numba 0.59 a dtype numba has no type for (np.longdouble,
#: np.clongdouble) escapes its argument typing as NumbaValueError (an array) or
#: NumbaNotImplementedError (a list of such scalars), neither a ValueError
KERNEL_ARGUMENT_ERRORS: tuple[type[Exception], ...] = (TypeError, ValueError, NumbaValueError,
                                                      NumbaNotImplementedError)

NOTICE = ("armdyn: compiling the numerical kernels on first use (10–30 s, once; later runs "
          "load them from the cache) ...")


# --------------------------------------------------------------------------- source stamps
def _module_file(module: str) -> Path | None:
    """The source file of an armdyn module name ('armdyn.kinematics._spatial'), or None."""
    parts = module.split(".")
    if parts[0] != "armdyn":
        return None
    base = PACKAGE_DIR.joinpath(*parts[1:])
    if base.with_suffix(".py").is_file():
        return base.with_suffix(".py")
    if (base / "__init__.py").is_file():
        return base / "__init__.py"
    return None


def _package_of(path: Path) -> str:
    """The package a source file belongs to (for relative imports)."""
    rel = path.relative_to(PACKAGE_DIR).with_suffix("")
    return ".".join(["armdyn", *rel.parts[:-1]])


_BLOCKS = ("body", "orelse", "finalbody", "handlers", "cases")


def import_statements(body: list[ast.stmt]) -> Iterator[ast.Import | ast.ImportFrom]:
    """Every import statement in a list of statements and in the blocks nested in them
    (function and class bodies, if/for/while/try/with/match blocks). Only statements are
    visited: an import is never inside an expression, and skipping the expressions makes
    this about ten times faster than ``ast.walk``, which every process pays for each kernel
    file it loads from the cache."""
    for node in body:
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            yield node
            continue
        for field in _BLOCKS:
            block = getattr(node, field, None)
            if block:
                yield from import_statements(block)


@lru_cache(maxsize=None)
def _direct_imports(path: Path) -> frozenset[Path]:
    """armdyn source files that ``path`` imports (``import armdyn.x``, ``from armdyn.x import
    y`` with y a module or a name, relative imports)."""
    try:
        tree = ast.parse(path.read_bytes())
    except (OSError, SyntaxError):
        return frozenset()
    found: set[Path] = set()
    for node in import_statements(tree.body):
        if isinstance(node, ast.Import):
            for alias in node.names:
                f = _module_file(alias.name)
                if f is not None:
                    found.add(f)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                pkg = _package_of(path).split(".")
                pkg = pkg[:len(pkg) - node.level + 1]
                module = ".".join(pkg + ([node.module] if node.module else []))
            else:
                module = node.module or ""
            f = _module_file(module)
            if f is not None:
                found.add(f)
            for alias in node.names:
                sub = _module_file(f"{module}.{alias.name}")
                if sub is not None:
                    found.add(sub)
    return frozenset(found)


def dependencies(path: Path) -> list[Path]:
    """``path`` and every armdyn source file it imports, transitively, sorted."""
    seen: set[Path] = set()
    todo = [path.resolve()]
    while todo:
        f = todo.pop()
        if f in seen:
            continue
        seen.add(f)
        todo.extend(_direct_imports(f) - seen)
    return sorted(seen)


def source_stamp(path: Path) -> str:
    """SHA-256 over the contents of ``path`` and of :func:`dependencies` (with their names)."""
    h = hashlib.sha256()
    for f in dependencies(path):
        h.update(str(f.relative_to(PACKAGE_DIR)).encode())
        h.update(b"\0")
        h.update(f.read_bytes())
        h.update(b"\0")
    return h.hexdigest()


# numba 0.59-0.60 call the locators _InTreeCacheLocator and _UserProvidedCacheLocator
_InTree = getattr(caching, "InTreeCacheLocator", None) or caching._InTreeCacheLocator
_UserProvided = (getattr(caching, "UserProvidedCacheLocator", None)
                 or caching._UserProvidedCacheLocator)


class _ArmdynLocator(_InTree):  # type: ignore[misc, valid-type]
    """numba's in-tree locator (``__pycache__`` next to the module, or ``NUMBA_CACHE_DIR``)
    with the source stamp of :func:`source_stamp`, for functions defined in armdyn."""

    def __init__(self, py_func: Any, py_file: str) -> None:
        super().__init__(py_func, py_file)
        from numba.core import config
        if config.CACHE_DIR:
            self._cache_path = _UserProvided(py_func, py_file).get_cache_path()

    def get_source_stamp(self) -> Any:
        return ("armdyn", source_stamp(Path(self._py_file)))

    @classmethod
    def from_function(cls, py_func: Any, py_file: str) -> "_ArmdynLocator | None":
        try:
            Path(py_file).resolve().relative_to(PACKAGE_DIR)
        except (ValueError, OSError):
            return None
        self = cls(py_func, py_file)
        try:
            self.ensure_cache_path()
        except OSError:
            return None
        return self


if _ArmdynLocator not in caching.CacheImpl._locator_classes:
    caching.CacheImpl._locator_classes.insert(0, _ArmdynLocator)


# --------------------------------------------------------------------------- notice
_notice_shown = False


def compile_notice() -> None:
    """Print :data:`NOTICE` on stderr, once per process."""
    global _notice_shown
    if not _notice_shown:
        _notice_shown = True
        print(NOTICE, file=sys.stderr, flush=True)


def _in_cache(dispatcher: Any, signature: str) -> bool:
    """True if numba's disk cache holds ``signature`` for ``dispatcher`` (fresh)."""
    try:
        cache = dispatcher._cache
        key = cache._index_key(signature, dispatcher.targetctx.codegen())
        return key in cache._cache_file._load_index()
    except Exception:  # noqa: BLE001 - a private API: on any doubt, say nothing
        return True


# --------------------------------------------------------------------------- compiling
@contextmanager
def gc_paused() -> Iterator[None]:
    """Python's cyclic garbage collector paused for the block, then restored as it was.

    numba's compiler allocates millions of short-lived objects while it compiles; each
    automatic collection on the way rescans every object alive in the process, which costs
    about a tenth of a cold first run. Wrap the calls that may compile (a kernel's first call,
    the compiled loop's first chunk): nothing is collected during the block, and the garbage
    is collected by the next automatic collection after it."""
    was = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was:
            gc.enable()


def _cpus() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        return os.cpu_count() or 1


def compile_in_worker(dispatcher: Any, signature: tuple) -> subprocess.Popen | None:
    """Start compiling ``dispatcher`` (a numba function of armdyn) for ``signature`` (a tuple
    of numba types) in another Python process, into the disk cache, so that this process
    loads it from there instead of compiling it itself while it compiles something else;
    wait for it with :func:`join_worker` before the compilation that needs it.

    Returns None (nothing started: compile here as usual) where it cannot help: the
    signature already compiled in this process or in the cache, no disk cache, one CPU, or
    ``ARMDYN_PARALLEL_COMPILE=0``. The worker imports this same armdyn package and compiles
    the same source (the cache stamp is the same); if it fails, this process compiles the
    function itself when it needs it, as without the worker."""
    if os.environ.get("ARMDYN_PARALLEL_COMPILE", "1") == "0" or _cpus() < 2:
        return None
    try:
        if signature in dispatcher.overloads or not isinstance(
                dispatcher._cache._impl.locator, _ArmdynLocator):
            return None
        if _in_cache(dispatcher, signature):
            return None
        payload = pickle.dumps((dispatcher.py_func.__module__, dispatcher.py_func.__name__,
                                signature))
    except Exception:  # noqa: BLE001 - no cache object, unpicklable types: compile here
        return None
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(
        [str(PACKAGE_DIR.parent)] + ([env["PYTHONPATH"]] if env.get("PYTHONPATH") else []))
    try:
        proc = subprocess.Popen([sys.executable, "-c", "import armdyn._jit as j; j._worker()"],
                                stdin=subprocess.PIPE, stdout=subprocess.DEVNULL,
                                stderr=subprocess.DEVNULL, env=env)
        assert proc.stdin is not None
        proc.stdin.write(payload)
        proc.stdin.close()
    except OSError:
        return None
    return proc


def join_worker(proc: subprocess.Popen | None, timeout: float = 600.0) -> None:
    """Wait for a worker of :func:`compile_in_worker` (None: nothing to wait for); a worker
    still running after ``timeout`` seconds is stopped."""
    if proc is None:
        return
    try:
        proc.wait(timeout=timeout)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()


def _worker() -> None:
    """The worker process of :func:`compile_in_worker`: reads (module, name, signature) on
    stdin and compiles that function into the disk cache."""
    import importlib

    module, name, signature = pickle.loads(sys.stdin.buffer.read())
    fn = getattr(importlib.import_module(module), name)
    with gc_paused():
        fn.compile(signature)


# --------------------------------------------------------------------------- kernels
compile_seconds: dict[str, float] = {}
"""Seconds each kernel took to compile or load in this process, by qualified name."""


class _LazyKernel:
    def __init__(self, fn: Callable[..., Any], signature: str, parallel: bool,
                 nrt: bool) -> None:
        self._fn = fn
        self._signature = signature
        self._parallel = parallel
        self._nrt = nrt
        self._compiled: Any = None
        self.__name__ = fn.__name__
        self.__qualname__ = fn.__qualname__
        self.__doc__ = fn.__doc__
        self.__module__ = fn.__module__
        self.py_func = fn

    def compile(self) -> Any:
        """Compile now (or load from the cache) and return the numba dispatcher."""
        if self._compiled is None:
            t0 = time.perf_counter()
            opts = {} if self._nrt else {"_nrt": False}
            disp = njit(cache=True, parallel=self._parallel, **opts)(self._fn)
            if not _in_cache(disp, self._signature):
                compile_notice()
            with gc_paused():
                disp.compile(self._signature)
            disp.disable_compile()
            self._compiled = disp
            setattr(sys.modules[self._fn.__module__], self._fn.__name__, disp)
            compile_seconds[f"{self.__module__}.{self.__name__}"] = time.perf_counter() - t0
        return self._compiled

    def __call__(self, *args: Any) -> Any:
        return (self._compiled or self.compile())(*args)


def kernel(signature: str, *, parallel: bool = False, nrt: bool = True
           ) -> Callable[[Callable[..., Any]], _LazyKernel]:
    """Decorator: a numba kernel with this explicit signature, compiled on first call.
    ``parallel=True`` lets its ``prange`` loops (the batched kernels) use every core.
    ``nrt=False`` compiles it without numba's reference-counting runtime: no array is
    allocated inside (work arrays come from :func:`armdyn._stack.stack_rows`), and each array
    argument costs less to pass in from Python (:mod:`armdyn._stack`)."""

    def wrap(fn: Callable[..., Any]) -> _LazyKernel:
        return _LazyKernel(fn, signature, parallel, nrt)

    return wrap
