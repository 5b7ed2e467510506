"""Where a run's files go, and how they get there: together or not at all.

A run writes ``log.npz``, ``log.csv``, ``summary.json`` (the ``armdyn run --json`` object) and
its figures into a staging folder beside the target (``.<target>.staging-<pid>-<random>``),
then renames that folder onto the target in one ``os.rename``: an interrupted run leaves no
file that looks complete (its staging folder is removed), and the target never holds files of
two runs. Before simulating, the run claims the target with a lock folder
(``.<target>.lock``, made with ``os.mkdir``, which only one process can do): that checks that
the place can be written, and a second run into the same folder is refused at once instead of
mixing its files with the first one's. A lock whose process is gone is taken over.

Each run has its own folder by default: ``results/<scenario>/<run-id>``, the id derived from
the run's options (:func:`run_id`), so two runs with different options keep both results and a
rerun with the same options replaces its own earlier folder (whole, atomically; a seed makes
the run repeatable, and ``armdyn run`` says that it replaced one). ``--out DIR``
is used exactly; a DIR that holds files already is refused unless ``overwrite`` is asked for
(then the old folder is moved aside and removed once the new one is in place).
"""

from __future__ import annotations

import dataclasses
import errno
import hashlib
import os
import secrets
import shutil
from pathlib import Path
from types import TracebackType
from typing import Any

from armdyn import _json as strict_json
from armdyn._fields import short
from armdyn.errors import ScenarioError
from armdyn.experiments.scenario import Scenario

__all__ = ["RunFolder", "default_out", "run_id"]


def run_id(scenario: Scenario) -> str:
    """A folder name for this run's options: readable figures plus a hash of every field, e.g.
    ``250hz-kp1000-kd50-4f0c2a91`` (``-payload2kg``, ``-delay0.02s``, ``-mujoco``, the robot
    when it is not the file's, appear when they are set)."""
    c = scenario.controller
    parts = [f"{scenario.control_hz:g}hz", f"kp{c.kp_position:g}", f"kd{c.kd_position:g}"]
    if scenario.payload.mass_kg > 0:
        parts.append(f"payload{scenario.payload.mass_kg:g}kg")
    if scenario.delay_s > 0:
        parts.append(f"delay{scenario.delay_s:g}s")
    if scenario.backend != "builtin":
        parts.append(scenario.backend)
    if scenario.home is not None or scenario.robot.source != "itech":
        parts.append("".join(ch if ch.isalnum() or ch in "._-" else "_" for ch in scenario.robot.label)[:40])
    fields = {f.name: getattr(scenario, f.name) for f in dataclasses.fields(scenario)
              if f.name not in ("description", "source")}
    digest = hashlib.sha256(repr(sorted(fields.items())).encode()).hexdigest()[:8]
    name = "-".join(p.replace("/", "_") for p in parts) + f"-{digest}"
    return name.replace("nan", "x")


def default_out(scenario: Scenario) -> Path:
    """``results/<scenario name>/<run id>`` (the name is checked to be a plain name)."""
    return Path("results") / scenario.name / run_id(scenario)


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


class RunFolder:
    """Claim ``target``, stage files beside it, then move them into place at once.

        with RunFolder(out, overwrite=False) as folder:   # claims (checks) before the run
            result = run_scenario(...)
            write files into folder.staging
            folder.commit()                                # one rename; else nothing appears

    Args:
        target: the run's folder.
        overwrite: replace a target that holds files (else refused when claimed).

    Raises (on entering):
        ScenarioError: the target is empty text, a file, holds files (without ``overwrite``),
            cannot be written, or another run holds its lock; the message names it.
    """

    def __init__(self, target: str | Path, *, overwrite: bool = False, what: str = "--out") -> None:
        text = str(target)
        if not text.strip():
            raise ScenarioError(f"{what}: expected a folder, got ''")
        self.target = Path(text)
        self.overwrite = overwrite
        self.what = what
        self.lock: Path | None = None
        self.staging: Path = self.target
        self.committed = False
        #: True once :meth:`commit` replaced files of an earlier run at the target
        self.replaced = False

    # -- claim ---------------------------------------------------------------------------------

    def _check_target(self) -> None:
        t = self.target
        where = f"{self.what} {short(str(t), 200)}"
        if t.exists() or t.is_symlink():
            if not t.is_dir():
                raise ScenarioError(f"{where}: exists and is not a folder")
            if any(t.iterdir()) and not self.overwrite:
                raise ScenarioError(f"{where}: holds files of an earlier run; choose another "
                                    f"folder, remove it, or pass --overwrite")

    def __enter__(self) -> RunFolder:
        t = self.target
        where = f"{self.what} {short(str(t), 200)}"
        if len(t.name) > 200:
            raise ScenarioError(f"{where}: the folder name is {len(t.name)} characters; at most 200")
        self._check_target()
        parent = t.parent
        try:
            parent.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise ScenarioError(f"{where}: cannot create {short(str(parent), 200)} "
                                f"({exc.strerror or exc})") from None
        lock = parent / f".{t.name}.lock"
        for _attempt in range(2):
            try:
                os.mkdir(lock)
                break
            except FileExistsError:
                pid = self._lock_pid(lock)
                if pid is not None and _pid_alive(pid) and pid != os.getpid():
                    raise ScenarioError(f"{where}: another run (process {pid}) is writing there") from None
                shutil.rmtree(lock, ignore_errors=True)      # its process is gone: take over
            except OSError as exc:
                raise ScenarioError(f"{where}: cannot write in {short(str(parent), 200)} "
                                    f"({exc.strerror or exc})") from None
        else:
            raise ScenarioError(f"{where}: cannot claim the folder (lock {lock.name})")
        self.lock = lock
        try:
            (lock / "pid").write_text(str(os.getpid()))
            self._check_target()
            self.staging = parent / f".{t.name}.staging-{os.getpid()}-{secrets.token_hex(4)}"
            self.staging.mkdir()
        except (OSError, ScenarioError) as exc:
            self._release()
            if isinstance(exc, ScenarioError):
                raise
            raise ScenarioError(f"{where}: cannot write in {short(str(parent), 200)} "
                                f"({exc.strerror or exc})") from None
        return self

    @staticmethod
    def _lock_pid(lock: Path) -> int | None:
        try:
            return int((lock / "pid").read_text().strip())
        except (OSError, ValueError):
            return None

    # -- write ---------------------------------------------------------------------------------

    def write_json(self, name: str, data: dict[str, Any]) -> Path:
        """Write ``data`` as ``name`` into the staging folder."""
        path = self.staging / name
        path.write_text(strict_json.dumps(data, indent=2) + "\n", encoding="utf-8")
        return path

    def commit(self) -> list[Path]:
        """Move the staged files into place (one rename); returns their final paths."""
        names = sorted(p.name for p in self.staging.iterdir())
        for p in self.staging.iterdir():
            _fsync(p)
        aside: Path | None = None
        t = self.target
        if t.exists():
            if any(t.iterdir()):
                if not self.overwrite:
                    raise ScenarioError(f"{self.what} {t}: another run wrote it meanwhile; "
                                        f"this run's files are not kept")
                aside = t.parent / f".{t.name}.old-{os.getpid()}-{secrets.token_hex(4)}"
                os.rename(t, aside)
            else:
                t.rmdir()
        try:
            os.rename(self.staging, t)
        except OSError as exc:
            if aside is not None:
                os.rename(aside, t)
            if exc.errno in (errno.ENOTEMPTY, errno.EEXIST):
                raise ScenarioError(f"{self.what} {t}: another run wrote it meanwhile") from None
            raise
        self.committed = True
        self.replaced = aside is not None
        if aside is not None:
            shutil.rmtree(aside, ignore_errors=True)
        return [t / n for n in names]

    # -- clean up ------------------------------------------------------------------------------

    def _release(self) -> None:
        if self.lock is not None:
            shutil.rmtree(self.lock, ignore_errors=True)
            self.lock = None

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        if not self.committed and self.staging != self.target:
            shutil.rmtree(self.staging, ignore_errors=True)
        self._release()


def _fsync(path: Path) -> None:
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)
