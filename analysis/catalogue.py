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

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def caldera_binary():
    """The caldera binary: $CALDERA, or build/caldera beside this folder."""
    return os.environ.get("CALDERA", os.path.join(ROOT, "build", "caldera"))


def study_ids(db, study):
    """The run ids of a study: a study file's path, or a name in workflows/ (without .toml)."""
    path = study if study.endswith(".toml") else os.path.join(ROOT, "workflows", study + ".toml")
    out = subprocess.run([caldera_binary(), "run", path, "--dry-run", "--catalog", db], check=True,
                         capture_output=True, text=True).stdout
    return [line.split()[0] for line in out.splitlines() if re.match(r"^[0-9a-f]{16}\s", line)]


def number(value):
    """A metric's value: SQLite keeps NaN as NULL."""
    return float("nan") if value is None else float(value)


@functools.lru_cache(maxsize=None)
def physics_defaults():
    """{key: default as the catalogue stores it} for the physics parameters with a plain default
    (`caldera params --format json`). A run catalogued before such a parameter existed has no row
    for it and ran as its default says, as `caldera query` takes it."""
    out = subprocess.run([caldera_binary(), "params", "--format", "json"], check=True, capture_output=True,
                         text=True).stdout
    return {p["key"]: p["stored_default"] for p in json.loads(out)
            if p["physics"] and p["stored_default"] is not None}


def load_runs(db, ids):
    """{id: {"status", "error", "params": {key: value}, "metrics": {name: value},
    "curve": [(delta, fy)], "time": [t of each sample]}} for the ids the catalogue holds, in the
    order given. A physics parameter with a plain default that a run has no row for (a run
    catalogued before the parameter existed) is in "params" at that default, as `caldera query`
    takes it; a stored NULL stays None."""
    defaults = physics_defaults()
    con = sqlite3.connect(f"file:{db}?mode=ro", uri=True)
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
