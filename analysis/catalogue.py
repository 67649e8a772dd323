"""Reading a study's runs from the run catalogue, for the figure scripts in this folder.

Two studies may share a run (the H = 0.2 m critical-state run of paper_load_depths is also
paper_critical_state_box's). The catalogue's study_runs table records every study that planned a
run, but a catalogue from before that table kept only the first, so a study's runs are found by
id: the ids `caldera run STUDY --dry-run` lists, whatever the catalogue's age. CALDERA names the
binary (default build/caldera beside this folder).
"""
import functools
import json
import os
import re
import sqlite3
import subprocess
import sys
import urllib.parse

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def fail(message):
    """Ends the script on bad input: `message` on stderr, exit status 1, and (since every
    script checks its inputs and output paths before it writes) nothing written."""
    sys.exit(f"error: {message}")


def exit_on_help(doc):
    """For the scripts that read sys.argv themselves: -h or --help prints `doc` (the script's
    usage) on stdout and ends with status 0, as argparse does."""
    if any(a in ("-h", "--help") for a in sys.argv[1:]):
        print(doc.strip())
        sys.exit(0)


def check_catalogue(db):
    """Fails unless `db` is a caldera catalogue: an SQLite file with a runs table."""
    if not os.path.exists(db):
        fail(f"{db}: no catalogue here (expected the SQLite file `caldera run` writes, such as caldera.db)")
    if os.path.isdir(db):
        fail(f"{db}: is a folder; expected the catalogue's file (such as {os.path.join(db, 'caldera.db')})")
    try:
        with open(db, "rb") as f:
            header = f.read(16)
    except OSError as e:
        fail(f"{db}: cannot read the catalogue ({e.strerror})")
    if not header:
        fail(f"{db}: an empty file, not a catalogue yet (run a study with --catalog {db} first)")
    if header != b"SQLite format 3\0":
        fail(f"{db}: not a catalogue (not an SQLite database)")
    try:
        con = connect(db)
        con.execute("SELECT id, status FROM runs LIMIT 1").fetchall()
        con.close()
    except sqlite3.DatabaseError as e:
        fail(f"{db}: not a caldera catalogue ({e}; expected its runs table)")


def connect(db):
    """A read-only connection that creates nothing beside the catalogue. SQLite's mode=ro makes
    the -wal and -shm files of a WAL database where they are missing and leaves them, owned by
    this process, which would stop another user who owns the catalogue from writing it; so a
    catalogue with no write-ahead log to read is opened immutable (no files, no locks: it assumes
    nobody writes it meanwhile), as caldera's own reading commands do."""
    wal = db + "-wal"
    has_log = os.path.isfile(wal) and os.path.getsize(wal) > 0
    with open(db, "rb") as f:
        header = f.read(20)
    # Bytes 18 and 19 of the header are 2 for a WAL database (sqlite.org, "Database File
    # Format"). A rollback-journal database is read with mode=ro, which locks as it reads and
    # creates nothing: immutable would read a file another process is rewriting.
    in_wal = len(header) == 20 and header[18] == 2 and header[19] == 2
    if has_log and not os.path.exists(db + "-shm"):
        fail(f"{db}: a write-ahead log ({wal}) is left beside the catalogue without its -shm file, by a process "
             "that did not close it, and reading it would create that file; a caldera command that may write "
             "the catalogue (such as `caldera status`, run by its owner) recovers it")
    # One leading '/': after "file://" an empty host ("//x" would name the host x).
    path = "/" + os.path.abspath(db).lstrip("/")
    uri = "file://" + urllib.parse.quote(path) + ("?immutable=1" if in_wal and not has_log else "?mode=ro")
    return sqlite3.connect(uri, uri=True)


def check_output(path, what="output file"):
    """Fails unless `path` can be written as a file: not a folder, in a folder that exists; a
    figure's name must end in a format matplotlib writes."""
    if not path:
        fail(f"expected the {what}'s path, got an empty one")
    folder = os.path.dirname(os.path.abspath(path))
    if what == "figure":
        import matplotlib.figure  # only the scripts that draw need it

        kinds = matplotlib.figure.Figure().canvas.get_supported_filetypes()
        ext = os.path.splitext(path)[1][1:].lower()
        if ext and ext not in kinds:
            fail(f"{path}: .{ext} is not a figure format matplotlib writes (expected one of "
                 f"{', '.join(sorted(kinds))})")
    if os.path.isdir(path):
        fail(f"{path}: is a folder; expected the {what}'s path")
    if os.path.exists(folder) and not os.path.isdir(folder):
        fail(f"{path}: {folder} is a file, not a folder")
    if not os.path.isdir(folder):
        fail(f"{path}: the folder {folder} does not exist; create it first")


def check_output_folder(path, what="output folder"):
    """Fails unless `path` is a folder or can be made one: the nearest of it and its parents that
    exists is a folder."""
    if not path:
        fail(f"expected the {what}'s path, got an empty one")
    if os.path.exists(path) and not os.path.isdir(path):
        fail(f"{path}: is a file; expected the {what}")
    ancestor = os.path.abspath(path)
    while not os.path.exists(ancestor):
        ancestor = os.path.dirname(ancestor)
    if not os.path.isdir(ancestor):
        fail(f"{path}: {ancestor} is a file, not a folder")


def save_figure(fig, path, **kwargs):
    """fig.savefig(path), through a temporary file beside it, so that the path holds either the
    old file or the whole new one."""
    tmp = f"{path}.tmp{os.getpid()}"
    fmt = os.path.splitext(path)[1][1:] or "png"
    try:
        fig.savefig(tmp, format=fmt, **kwargs)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)


def write_text(path, text):
    """Writes `text` to `path` whole or not at all, as save_figure does."""
    tmp = f"{path}.tmp{os.getpid()}"
    try:
        with open(tmp, "w") as f:
            f.write(text)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)


def open_results(path):
    """The results file (HDF5) at `path`, opened to read; fails with the path when it is not one."""
    import h5py  # only the scripts that read results need it

    if not os.path.isfile(path):
        fail(f"{path}: no results file here (expected the results.h5 of a run)")
    try:
        return h5py.File(path, "r")
    except OSError as e:
        fail(f"{path}: not a results file ({e})")


def caldera_binary():
    """The caldera binary: $CALDERA, or build/caldera beside this folder."""
    return os.environ.get("CALDERA", os.path.join(ROOT, "build", "caldera"))


def study_ids(db, study):
    """The run ids of a study: a study file's path, or a name in workflows/ (without .toml)."""
    check_catalogue(db)
    path = study if study.endswith(".toml") else os.path.join(ROOT, "workflows", study + ".toml")
    if not os.path.isfile(path):
        fail(f"{study}: no such study (expected a study file, or the name of one in {os.path.join(ROOT, 'workflows')})")
    out = caldera(["run", path, "--dry-run", "--catalog", db])
    return [line.split()[0] for line in out.splitlines() if re.match(r"^[0-9a-f]{16}\s", line)]


def caldera(args):
    """The standard output of `caldera ARGS`; fails with caldera's own message when it does."""
    binary = caldera_binary()
    try:
        done = subprocess.run([binary] + args, capture_output=True, text=True)
    except OSError as e:
        fail(f"{binary}: cannot run caldera ({e.strerror}); build it, or set CALDERA to its path")
    if done.returncode != 0:
        fail(f"caldera {' '.join(args)}: {done.stderr.strip() or f'exit status {done.returncode}'}")
    return done.stdout


def number(value):
    """A metric's value: SQLite keeps NaN as NULL."""
    return float("nan") if value is None else float(value)


@functools.lru_cache(maxsize=None)
def physics_defaults():
    """{key: default as the catalogue stores it} for the physics parameters with a plain default
    (`caldera params --format json`). A run catalogued before such a parameter existed has no row
    for it and ran as its default says, as `caldera query` takes it."""
    out = caldera(["params", "--format", "json"])
    return {p["key"]: p["stored_default"] for p in json.loads(out)
            if p["physics"] and p["stored_default"] is not None}


def load_runs(db, ids):
    """{id: {"status", "error", "params": {key: value}, "metrics": {name: value},
    "curve": [(delta, fy)], "time": [t of each sample]}} for the ids the catalogue holds, in the
    order given. A physics parameter with a plain default that a run has no row for (a run
    catalogued before the parameter existed) is in "params" at that default, as `caldera query`
    takes it; a stored NULL stays None."""
    check_catalogue(db)
    defaults = physics_defaults()
    con = connect(db)
    runs = {}
    for rid in ids:
        row = con.execute("SELECT status, error FROM runs WHERE id = ?", (rid,)).fetchone()
        if row is None:
            continue
        runs[rid] = {
            "status": row[0], "error": row[1] or "",
            "params": {**defaults,
                       **dict(con.execute("SELECT key, value FROM parameters WHERE run_id = ?", (rid,)))},
            "metrics": {k: number(v) for k, v in con.execute("SELECT name, value FROM metrics WHERE run_id = ?",
                                                              (rid,))},
            "curve": con.execute("SELECT delta, fy FROM load_curve WHERE run_id = ? ORDER BY sample",
                                 (rid,)).fetchall(),
            "time": [t for (t,) in con.execute("SELECT time FROM load_curve WHERE run_id = ? ORDER BY sample",
                                                (rid,))],
        }
    con.close()
    return runs


def require_metrics(db, runs, names):
    """Fails unless every run of {id: run} (as load_runs gives them) recorded every metric named."""
    for rid, run in runs.items():
        for name in names:
            if name not in run["metrics"]:
                fail(f"{db}: run {rid} recorded no metric {name}")


def snapshot_keys(f, path):
    """The snapshot groups of an open results file, in order; fails when it has none."""
    keys = sorted(f["snapshots"].keys()) if "snapshots" in f else []
    if not keys:
        fail(f"{path}: the results file holds no snapshot (the run stopped before its lowering)")
    return keys


def done_runs(db, study):
    """The study's runs that are done, as load_runs gives them."""
    return {k: r for k, r in load_runs(db, study_ids(db, study)).items() if r["status"] == "done"}


# What two runs of one configuration may differ in when only their start differs: where the
# particles started, the study a run was first catalogued under, the thread count and the
# output.* keys (none of them physics but the start).
START_KEYS = {"scene.jitter", "scene.jitter_seed", "study.name", "study.description", "numerics.threads"}


def differences_beyond_start(a, b):
    """The parameters, sorted, in which two runs' parameter dicts (as load_runs gives them, a
    missing physics row already at its default) differ other than the start."""
    return sorted(k for k in set(a) | set(b)
                  if k not in START_KEYS and not k.startswith("output.") and a.get(k) != b.get(k))
