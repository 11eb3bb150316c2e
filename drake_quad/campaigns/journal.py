"""The sample journal of a campaign: ``DIR/journal.jsonl``, one JSON line
per record, appended as the campaign runs and fsynced after every append,
so at any moment the folder holds every row finished so far.

Records (``"record"`` names the kind):

- ``campaign`` (the first line): the resolved campaign configuration
  (``config``, what :func:`~drake_quad.campaigns.mc_schema.
  montecarlo_from_dict` reads), its hash (:func:`config_hash`), the code
  version (:func:`code_version`) and the campaign file it came from;
- ``plan``: the tasks a run planned, each a list of sample indices flown
  together (one batched diagram per task), with the backend that ran them;
  a resumed run re-flies an unfinished task with the same samples, so its
  rows are the rows an uninterrupted run gives;
- ``sample``: one finished sample: its ``index``, ``seed``, the
  configuration hash, the code version and its result ``row``.

A line is written whole or not at all: an append that fails (a full disk,
a file-size limit) is cut back to the last complete line before the error
is raised, and a reader ignores a torn last line (a process killed in the
middle of a write); :meth:`Journal.open` cuts it off before appending.
"""

from __future__ import annotations

import datetime
import errno
import hashlib
import json
import math
import os
import pathlib
import subprocess

JOURNAL_NAME = "journal.jsonl"
FORMAT = 1
#: Fields of the resolved configuration that say how many samples and where
#: they run, not what a sample flies: left out of the hash (a campaign is
#: extended by --n and resumed on other workers).
UNHASHED_FIELDS = ("n", "workers")
#: Row fields that measure the machine, not the sample (they differ between
#: two runs of the same sample).
TIMING_FIELDS = ("wall_time", "cpu_time")
_DISK_FULL = {errno.ENOSPC, errno.EFBIG, errno.EDQUOT}


class JournalWriteError(OSError):
    """An append that did not reach the disk; the journal is intact up to
    its last complete line (``rows`` of them are samples)."""

    def __init__(self, path, cause: OSError, rows: int):
        self.path, self.cause, self.rows = pathlib.Path(path), cause, rows
        what = ("the disk is full or the file-size limit is reached"
                if cause.errno in _DISK_FULL else "the write failed")
        super().__init__(
            cause.errno, f"cannot append to {self.path}: {what} "
            f"({cause.strerror or cause}); the journal holds {rows} complete "
            "sample rows, up to the last whole line")


def plain(value):
    """``value`` as JSON data (numpy scalars and arrays to Python, tuples
    to lists); NaN and infinities are kept (JSON's NaN/Infinity)."""
    if isinstance(value, dict):
        return {str(k): plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [plain(v) for v in value]
    if hasattr(value, "tolist"):
        return plain(value.tolist())
    return value


def _dumps(record: dict) -> str:
    return json.dumps(record, separators=(",", ":"), allow_nan=True)


def config_hash(config_data: dict) -> str:
    """SHA-256 of the resolved configuration, without
    :data:`UNHASHED_FIELDS` (canonical JSON: sorted keys)."""
    data = {k: v for k, v in config_data.items() if k not in UNHASHED_FIELDS}
    text = json.dumps(plain(data), sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()


def _git(root: pathlib.Path, *args) -> str | None:
    try:
        out = subprocess.run(["git", "-C", str(root), *args],
                             capture_output=True, timeout=30, check=True)
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.decode(errors="replace")


def code_version() -> dict:
    """The code that flies the samples: the package version, and when the
    package is in a git checkout its revision and, for uncommitted changes
    to the package, a digest of them (``git_modified``; None: clean)."""
    import drake_quad
    pkg = pathlib.Path(drake_quad.__file__).resolve().parent
    version = {"package": drake_quad.__version__, "git_revision": None,
               "git_modified": None}
    rev = _git(pkg, "rev-parse", "HEAD")
    if not rev:
        return version
    version["git_revision"] = rev.strip()
    status = _git(pkg, "status", "--porcelain", "--untracked-files=all",
                  "--", ".")
    if status and status.strip():
        digest = hashlib.sha256((_git(pkg, "diff", "HEAD", "--", ".") or "")
                                .encode())
        top = (_git(pkg, "rev-parse", "--show-toplevel") or "").strip()
        for line in sorted(status.splitlines()):
            if line.startswith("??") and top:
                path = pathlib.Path(top) / line[3:]
                digest.update(line.encode())
                if path.is_file():
                    digest.update(path.read_bytes())
        version["git_modified"] = digest.hexdigest()[:16]
    return version


def first_difference(old, new, path: str = "montecarlo"):
    """The dotted path of the first field where ``new`` differs from
    ``old`` (and the two values), or None."""
    if isinstance(old, dict) and isinstance(new, dict):
        for k in sorted(set(old) | set(new), key=str):
            if k in UNHASHED_FIELDS and path == "montecarlo":
                continue
            if k not in old or k not in new:
                return f"{path}.{k}", old.get(k), new.get(k)
            found = first_difference(old[k], new[k], f"{path}.{k}")
            if found:
                return found
        return None
    if isinstance(old, list) and isinstance(new, list) and \
            len(old) == len(new):
        for i, (a, b) in enumerate(zip(old, new)):
            found = first_difference(a, b, f"{path}[{i}]")
            if found:
                return found
        return None
    same = old == new or (isinstance(old, float) and isinstance(new, float)
                          and math.isnan(old) and math.isnan(new))
    return None if same else (path, old, new)


def _fsync_dir(folder: pathlib.Path) -> None:
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


class Journal:
    """The journal of the campaign in ``folder``. :meth:`create` starts
    one, :meth:`open` continues one (both append), :meth:`read` only reads
    (a journal being written by a running campaign is read whole up to its
    last complete line)."""

    def __init__(self, folder, header: dict, records: list, *, fd=None):
        self.folder = pathlib.Path(folder)
        self.path = self.folder / JOURNAL_NAME
        self.header = header
        self.plans = [r for r in records if r.get("record") == "plan"]
        self.rows: dict[int, dict] = {}
        for r in records:
            if r.get("record") == "sample":
                self.rows.setdefault(int(r["index"]), r["row"])
        self._fd = fd
        self._complete = 0

    # -- reading ---------------------------------------------------------
    @staticmethod
    def exists(folder) -> bool:
        return (pathlib.Path(folder) / JOURNAL_NAME).is_file()

    @staticmethod
    def _parse(path: pathlib.Path):
        """(records, bytes of complete lines) of a journal file."""
        data = path.read_bytes()
        # Complete lines end in a newline; what follows the last newline is
        # a write a kill interrupted (ignored, cut off by open()).
        good = data.rfind(b"\n") + 1
        records = []
        for k, line in enumerate(data[:good].split(b"\n")[:-1]):
            try:
                rec = json.loads(line)
            except ValueError:
                rec = None
            if not isinstance(rec, dict):
                raise ValueError(f"{path}: line {k + 1} is not a journal "
                                 "record (the file is damaged)")
            records.append(rec)
        if not records or records[0].get("record") != "campaign":
            raise ValueError(f"{path}: not a campaign journal (its first "
                             "line is not the campaign record)")
        header = records[0]
        if header.get("format") != FORMAT:
            raise ValueError(f"{path}: journal format "
                             f"{header.get('format')!r}; this code reads "
                             f"format {FORMAT}")
        for k, r in enumerate(records[1:], start=2):
            if r.get("record") == "sample" and \
                    r.get("config_hash") != header["config_hash"]:
                raise ValueError(f"{path}: line {k} has config_hash "
                                 f"{r.get('config_hash')}, the campaign "
                                 f"{header['config_hash']}")
        return records, good

    @classmethod
    def read(cls, folder) -> "Journal":
        """The journal of ``folder``, read only."""
        path = pathlib.Path(folder) / JOURNAL_NAME
        if not path.is_file():
            raise ValueError(f"{folder}: no campaign journal ({JOURNAL_NAME})"
                             " in this folder")
        records, good = cls._parse(path)
        journal = cls(folder, records[0], records[1:])
        journal._complete = good
        return journal

    # -- writing ---------------------------------------------------------
    @classmethod
    def create(cls, folder, *, config_data: dict, source: str | None,
               version: dict | None = None) -> "Journal":
        """A new journal in ``folder`` (created if needed) for the resolved
        configuration ``config_data``."""
        folder = pathlib.Path(folder)
        folder.mkdir(parents=True, exist_ok=True)
        header = {"record": "campaign", "format": FORMAT,
                  "config_hash": config_hash(config_data),
                  "code_version": version or code_version(),
                  "source": source,
                  "created": datetime.datetime.now(datetime.timezone.utc)
                  .isoformat(timespec="seconds"),
                  "config": plain(config_data)}
        path = folder / JOURNAL_NAME
        if path.exists():
            raise ValueError(f"{path}: a journal is already there")
        # The journal appears whole with its campaign record, or not at all.
        tmp = folder / f".{JOURNAL_NAME}.new"
        try:
            with open(tmp, "w", encoding="utf-8") as f:
                f.write(_dumps(header) + "\n")
                f.flush()
                os.fsync(f.fileno())
            os.replace(tmp, path)
        except OSError as e:
            tmp.unlink(missing_ok=True)
            raise JournalWriteError(path, e, 0) from e
        _fsync_dir(folder)
        return cls(folder, header, [],
                   fd=os.open(path, os.O_WRONLY | os.O_APPEND))

    @classmethod
    def open(cls, folder) -> "Journal":
        """The journal of ``folder`` opened to append (a torn last line is
        cut off first)."""
        journal = cls.read(folder)
        fd = os.open(journal.path, os.O_WRONLY | os.O_APPEND)
        if os.fstat(fd).st_size > journal._complete:
            os.ftruncate(fd, journal._complete)
            os.fsync(fd)
        journal._fd = fd
        return journal

    def check_resumable(self, config_data: dict, version: dict) -> None:
        """Raises ValueError naming the first field of the configuration
        (``montecarlo.<path>``) or of the code version
        (``code_version.<field>``) that differs from the journal's."""
        if config_hash(config_data) != self.header["config_hash"]:
            diff = first_difference(self.header["config"], plain(config_data))
            where = diff[0] if diff else "montecarlo (its hash)"
            old, new = (diff[1], diff[2]) if diff else ("", "")
            raise ValueError(
                f"--resume: {where} is {new!r} in this campaign and {old!r} "
                f"in the journal {self.path} (configuration hash "
                f"{config_hash(config_data)[:12]} vs "
                f"{self.header['config_hash'][:12]}); rows of two "
                "configurations are not one campaign: use another --out")
        old_v = self.header["code_version"]
        for k in sorted(set(old_v) | set(version)):
            if old_v.get(k) != version.get(k):
                raise ValueError(
                    f"--resume: code_version.{k} is {version.get(k)!r} here "
                    f"and {old_v.get(k)!r} in the journal {self.path}; rows "
                    "of two code versions are not one campaign: use another "
                    "--out (or the journal's code)")

    def _append(self, text: str) -> None:
        if self._fd is None:
            raise RuntimeError(f"{self.path}: journal opened read-only")
        data = memoryview(text.encode())
        start = os.lseek(self._fd, 0, os.SEEK_END)
        try:
            while data:
                data = data[os.write(self._fd, data):]
            os.fsync(self._fd)
        except OSError as e:
            try:  # back to the last complete line
                os.ftruncate(self._fd, start)
                os.fsync(self._fd)
            except OSError:
                pass
            raise JournalWriteError(self.path, e, len(self.rows)) from e

    def append_plan(self, tasks: list, **backend) -> None:
        """Records the tasks (lists of sample indices) a run is to fly."""
        rec = {"record": "plan", "tasks": [list(map(int, t)) for t in tasks],
               **plain(backend)}
        self._append(_dumps(rec) + "\n")
        self.plans.append(rec)

    def append_rows(self, rows: list) -> list:
        """Appends the rows whose index has none yet (one line each, one
        fsync); returns the rows appended."""
        new, seen = [], set(self.rows)
        for r in rows:
            i = int(r["index"])
            if i not in seen:
                seen.add(i)
                new.append(plain(r))
        if not new:
            return []
        h, v = self.header["config_hash"], self.header["code_version"]
        self._append("".join(_dumps(
            {"record": "sample", "index": int(r["index"]),
             "seed": r.get("seed"), "config_hash": h, "code_version": v,
             "row": r}) + "\n" for r in new))
        for r in new:
            self.rows[int(r["index"])] = r
        return new

    def close(self) -> None:
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    # -- views -------------------------------------------------------------
    def planned(self) -> set:
        """Every sample index some run planned."""
        return {i for p in self.plans for t in p["tasks"] for i in t}

    def task_of(self) -> dict:
        """index -> the task (tuple of indices) of the latest plan that has
        it."""
        out = {}
        for p in self.plans:
            for t in p["tasks"]:
                for i in t:
                    out[int(i)] = tuple(int(j) for j in t)
        return out

    def sorted_rows(self) -> list:
        return [self.rows[i] for i in sorted(self.rows)]


__all__ = ["JOURNAL_NAME", "Journal", "JournalWriteError", "TIMING_FIELDS",
           "UNHASHED_FIELDS", "code_version", "config_hash",
           "first_difference", "plain"]
