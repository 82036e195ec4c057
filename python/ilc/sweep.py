"""Parameter sweeps of the ilc workflows on Dask distributed.

A sweep runs one workflow (``lti``, ``simulate``, ``reproduce-paper`` or
``compare``) at many points, each an independent run of a base
configuration with some values replaced. The specification (a dict, or a
JSON / YAML file):

    command: lti                    # lti | simulate | reproduce-paper | compare
    config: msd.yaml                # lti: the base configuration file (relative to the spec) ...
    base: {...}                     # ... or the base configuration itself (lti), or
                                    # the command's options (the others; defaults for the rest)
    grid:                           # every combination of these values, or
      law.learning_gain: [0.5, 1.0]
      trials: [5, 10]
    samples: 100                    # a Monte Carlo of this many points,
    seed: 1                         # drawn with numpy's PCG64 from this seed,
    distributions:                  # one distribution per parameter:
      robot.inertia.link2.izz_kgm2: {scale: [0.9, 1.1]}   # base value times U(0.9, 1.1)
      tracker_noise: {uniform: [1.0e-5, 3.0e-5]}          # U(lo, hi)
      height: {normal: [6.1, 0.05]}                        # N(mean, std)
      seed: {integers: [1, 1000]}                          # an integer in [lo, hi]
    columns:                        # optional: the table's result numbers (default:
      final_rms: error_rms[-1]      # every top-level number but wall times, and the
                                    # last entry of lists of numbers)

A parameter is a dotted path into the base configuration (``law.Q[0][0]``
for an entry of a matrix), an option name of the command (``seed``,
``height``), or, for the robot commands, ``robot.<path>`` into the robot
parameter file (``robot.torsion.k3_nm_per_rad``). Naming a key the base
does not have, a value of another type than the base's, an unreachable
scheduler or an output folder holding another sweep is an error before any
point runs.

``ilc.sweep(spec)`` returns one record per point, in point order:
``{"params": {path: value}, "result": <the command's summary>}`` (a failed
point: ``"result": None`` and ``"error": <message>``). With ``out`` (and
always from ``ilc sweep SPEC --out DIR``) each point's record is written to
DIR/points/<key>.json by the client, atomically and once, as it arrives;
a sweep started again with the same DIR runs only the points without a
record. Then DIR/table.csv (the swept values and the chosen numbers per
point) and DIR/sweep.png are written.

Command line: ``python3 -m ilc sweep SPEC --out DIR [--workers N]
[--scheduler ADDRESS]`` (what ``ilc sweep`` runs). Exit codes: 0 every
point ran, 1 bad input, 2 some point failed (recorded), 3 an output could
not be written.
"""

import copy
import csv
import hashlib
import io
import itertools
import json
import math
import os
import re
import sys
import tempfile
import time

import numpy as np

__all__ = ["sweep", "plan", "run_point", "main"]

COMMANDS = ("lti", "simulate", "reproduce-paper", "compare")
# Points per sweep at most: each point is a record and a row, and the plan
# is built in memory before any point runs.
MAX_POINTS = 1_000_000

SPEC_KEYS = ("command", "config", "base", "grid", "samples", "seed", "distributions", "columns")

class SweepError(ValueError):
    """Bad input of a sweep (a ValueError): the message names the key,
    the value or the address."""


# ---------------------------------------------------------------------------
# Dotted paths

_TOKEN = re.compile(r"([^.\[\]]+)|\[(-?\d+)\]")


def _split(path):
    tokens = []
    for part in path.split("."):
        if not part:
            raise SweepError(f"parameter '{path}': empty component")
        pos = 0
        for m in _TOKEN.finditer(part):
            if m.start() != pos:
                raise SweepError(f"parameter '{path}': cannot read '{part}'")
            tokens.append(m.group(1) if m.group(1) is not None else int(m.group(2)))
            pos = m.end()
        if pos != len(part):
            raise SweepError(f"parameter '{path}': cannot read '{part}'")
    return tokens


def _lookup(tree, path, what, name=None):
    """The value at `path` in `tree`; errors name the parameter `name`
    (default: path)."""
    name = path if name is None else name
    node = tree
    for token in _split(path):
        if isinstance(token, int):
            if not isinstance(node, list) or not -len(node) <= token < len(node):
                raise SweepError(f"parameter '{name}': {what} has no entry [{token}] there")
            node = node[token]
        else:
            if not isinstance(node, dict) or token not in node:
                raise SweepError(f"parameter '{name}': {what} has no key '{token}'"
                                 + (f" (keys: {', '.join(map(str, node))})"
                                    if isinstance(node, dict) else ""))
            node = node[token]
    return node


def _assign(tree, path, value):
    tokens = _split(path)
    node = tree
    for token in tokens[:-1]:
        node = node[token]
    node[tokens[-1]] = value


def _kind(value):
    if isinstance(value, bool):
        return "a boolean"
    if isinstance(value, (int, float)):
        return "a number"
    if isinstance(value, str):
        return "a string"
    if isinstance(value, list):
        return "a list"
    if isinstance(value, dict):
        return "a map"
    if value is None:
        return "null"
    return type(value).__name__


def _plain(value):
    """numpy scalars and arrays as JSON values."""
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    return value


def _check_type(path, base_value, value):
    base_kind = _kind(base_value)
    kind = _kind(value)
    # An on/off option (payload) also takes a boolean.
    if base_value in ("on", "off") and kind == "a boolean":
        return
    # A one-element list of numbers (heights) also takes a number.
    if base_kind == "a list" and kind == "a number" and all(
            isinstance(v, (int, float)) and not isinstance(v, bool) for v in base_value):
        return
    if kind != base_kind:
        raise SweepError(f"parameter '{path}': value {value!r} is {kind}, but the base "
                         f"configuration's value {base_value!r} is {base_kind}")


# ---------------------------------------------------------------------------
# The plan: the points of a specification


def _yaml_loader():
    """PyYAML's safe loader with YAML 1.2's numbers (1e6, 3.78e6 are floats,
    as the toolkit's parser reads them; YAML 1.1 wants 3.78e+6)."""
    import yaml

    class Loader(yaml.SafeLoader):
        pass
    Loader.yaml_implicit_resolvers = {
        k: [r for r in v if r[0] != "tag:yaml.org,2002:float"]
        for k, v in yaml.SafeLoader.yaml_implicit_resolvers.items()}
    Loader.add_implicit_resolver(
        "tag:yaml.org,2002:float",
        re.compile(r"""^(?:[-+]?(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?)(?:[eE][-+]?[0-9]+)?
                    |[-+]?\.(?:inf|Inf|INF)|\.(?:nan|NaN|NAN))$""", re.X),
        list("-+0123456789."))
    return Loader


def _load_file(path):
    with open(path, encoding="utf-8") as f:
        text = f.read()
    if path.endswith(".json"):
        return json.loads(text)
    import yaml
    return yaml.load(text, Loader=_yaml_loader())


def _default_robot_file():
    from . import _core
    return _core.default_parameter_file()


class Plan:
    """A checked specification: the command, its base and the points."""

    def __init__(self, command, base, base_dir, points, columns, spec):
        self.command = command
        self.base = base                # lti: the config dict; others: the options dict
        self.base_dir = base_dir        # lti: where relative paths of the config point
        self.points = points            # [{path: value}] in point order
        self.columns = columns          # {name: path} or None
        self.spec = spec                # the normalised specification (JSON-able)
        text = json.dumps(spec, sort_keys=True)
        self.fingerprint = hashlib.sha256(text.encode()).hexdigest()[:16]

    def key(self, index):
        return f"p{index:0{max(5, len(str(len(self.points))))}d}"


def plan(spec, spec_dir=None):
    """Checks a specification (dict or path) and returns its Plan.
    @raises SweepError (a ValueError) naming the key or value at fault."""
    if isinstance(spec, (str, os.PathLike)):
        path = os.fspath(spec)
        if not os.path.isfile(path):
            raise SweepError(f"sweep specification {path}: no such file")
        try:
            spec = _load_file(path)
        except Exception as e:  # a syntax error of the file
            raise SweepError(f"sweep specification {path}: {e}") from None
        # Every fault of the file's content names the file.
        try:
            return plan(spec, os.path.dirname(os.path.abspath(path)))
        except SweepError as e:
            text = str(e)
            if text.startswith("sweep specification: "):
                text = text[len("sweep specification: "):]
            raise SweepError(f"sweep specification {path}: {text}") from None
    if not isinstance(spec, dict):
        raise SweepError("sweep specification: expected a map with 'command' and 'grid' or "
                         "'samples'")
    spec_dir = os.path.abspath(spec_dir or os.getcwd())
    for key in spec:
        if key not in SPEC_KEYS:
            raise SweepError(f"sweep specification: unknown key '{key}'; expected one of: "
                             + ", ".join(SPEC_KEYS))
    command = spec.get("command")
    if command not in COMMANDS:
        raise SweepError(f"sweep specification: 'command' must be one of {', '.join(COMMANDS)}, "
                         f"got {command!r}")

    # The base.
    robot = None
    if command == "lti":
        if ("config" in spec) == ("base" in spec):
            raise SweepError("sweep specification: an lti sweep needs one of 'config' (a file) "
                             "or 'base' (the configuration)")
        if "config" in spec:
            config_path = os.path.join(spec_dir, os.fspath(spec["config"]))
            if not os.path.isfile(config_path):
                raise SweepError(f"sweep specification: config {config_path}: no such file")
            base = _load_file(config_path)
            base_dir = os.path.dirname(os.path.abspath(config_path))
        else:
            base = copy.deepcopy(_plain(spec["base"]))
            base_dir = spec_dir
        if not isinstance(base, dict):
            raise SweepError("sweep specification: the lti base configuration must be a map")
    else:
        if "config" in spec:
            raise SweepError(f"sweep specification: 'config' is for lti sweeps; give the "
                             f"options of {command} as 'base'")
        from . import _core
        defaults = _core.default_options(command)
        given = _plain(spec.get("base", {}))
        if not isinstance(given, dict):
            raise SweepError("sweep specification: 'base' must be a map of options")
        for key, value in given.items():
            if key not in defaults:
                raise SweepError(f"sweep specification: base: unknown option '{key}' of "
                                 f"{command}; expected one of: {', '.join(defaults)}")
            _check_type(f"base.{key}", defaults[key], value)
        # Only the options given are passed to the command (the rest keep
        # the command's defaults); relative files are relative to the spec.
        base = dict(given)
        for key in ("params", "corrections", "solver"):
            if base.get(key):
                base[key] = os.path.join(spec_dir, base[key])
        base_dir = spec_dir

    def robot_tree():
        nonlocal robot
        if robot is None:
            robot = _load_file(base.get("params") or _default_robot_file())
        return robot

    def base_value(path):
        if command != "lti" and path.startswith("robot."):
            return _lookup(robot_tree(), path[len("robot."):], "the robot parameter file", path)
        if command != "lti":
            tokens = _split(path)
            if len(tokens) != 1 or tokens[0] not in defaults:
                raise SweepError(f"parameter '{path}': {command} has no option '{path}'; "
                                 f"expected one of: {', '.join(defaults)}, or robot.<key path>")
            return base.get(tokens[0], defaults[tokens[0]])
        return _lookup(base, path, "the base configuration")

    # The points.
    if ("grid" in spec) == ("samples" in spec):
        raise SweepError("sweep specification: give either 'grid' or 'samples' "
                         "(with 'distributions')")
    if "grid" in spec:
        grid = spec["grid"]
        if not isinstance(grid, dict) or not grid:
            raise SweepError("sweep specification: 'grid' must map parameters to lists of values")
        for bad in ("seed", "distributions"):
            if bad in spec:
                raise SweepError(f"sweep specification: '{bad}' is for Monte Carlo sweeps "
                                 "('samples')")
        axes = []
        for path, values in grid.items():
            values = _plain(values)
            if not isinstance(values, list) or not values:
                raise SweepError(f"grid: parameter '{path}': expected a non-empty list of values")
            reference = base_value(path)
            for v in values:
                _check_type(path, reference, v)
            axes.append((path, values))
        count = 1
        for _, values in axes:
            count *= len(values)
        if count > MAX_POINTS:
            raise SweepError(f"grid: {count} points, more than the {MAX_POINTS} a sweep may have")
        points = [dict(zip([a[0] for a in axes], combo))
                  for combo in itertools.product(*[a[1] for a in axes])]
        normalised = {"grid": {p: v for p, v in axes}}
    else:
        samples = spec["samples"]
        if isinstance(samples, bool) or not isinstance(samples, int) or samples < 1:
            raise SweepError(f"sweep specification: 'samples' must be an integer >= 1, got "
                             f"{samples!r}")
        if samples > MAX_POINTS:
            raise SweepError(f"sweep specification: 'samples' = {samples} points, more than the "
                             f"{MAX_POINTS} a sweep may have")
        seed = spec.get("seed", 1)
        if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
            raise SweepError(f"sweep specification: 'seed' must be an integer >= 0, got {seed!r}")
        dists = spec.get("distributions")
        if not isinstance(dists, dict) or not dists:
            raise SweepError("sweep specification: a Monte Carlo needs 'distributions' "
                             "(parameter: {uniform|normal|scale|integers: [a, b]})")
        rng = np.random.Generator(np.random.PCG64(seed))
        columns_drawn = {}
        for path, dist in dists.items():
            reference = base_value(path)
            if not isinstance(dist, dict) or len(dist) != 1:
                raise SweepError(f"distributions: parameter '{path}': expected one of "
                                 "{uniform: [lo, hi]}, {normal: [mean, std]}, "
                                 "{scale: [lo, hi]}, {integers: [lo, hi]}")
            (name, args), = dist.items()
            args = _plain(args)
            if (not isinstance(args, list) or len(args) != 2
                    or not all(isinstance(a, (int, float)) and not isinstance(a, bool)
                               for a in args)):
                raise SweepError(f"distributions: parameter '{path}': {name} needs two numbers, "
                                 f"got {args!r}")
            a, b = args
            if name == "integers":
                if not isinstance(reference, int) or isinstance(reference, bool):
                    raise SweepError(f"distributions: parameter '{path}': integers for a value "
                                     f"that is {_kind(reference)} ({reference!r})")
                drawn = [int(v) for v in rng.integers(int(a), int(b), samples, endpoint=True)]
            else:
                if _kind(reference) != "a number":
                    raise SweepError(f"distributions: parameter '{path}': {name} draws numbers, "
                                     f"but the base value {reference!r} is {_kind(reference)}")
                if name == "uniform":
                    drawn = rng.uniform(a, b, samples)
                elif name == "normal":
                    drawn = rng.normal(a, b, samples)
                elif name == "scale":
                    drawn = reference * rng.uniform(a, b, samples)
                else:
                    raise SweepError(f"distributions: parameter '{path}': unknown distribution "
                                     f"'{name}'; expected uniform, normal, scale or integers")
                drawn = [float(v) for v in drawn]
            columns_drawn[path] = drawn
        points = [{p: columns_drawn[p][i] for p in columns_drawn} for i in range(samples)]
        normalised = {"samples": samples, "seed": seed, "distributions": _plain(dists)}

    columns = spec.get("columns")
    if columns is not None:
        if isinstance(columns, list):
            columns = {str(c): str(c) for c in columns}
        if not isinstance(columns, dict) or not all(isinstance(v, str) for v in columns.values()):
            raise SweepError("sweep specification: 'columns' must map names to result paths "
                             "(e.g. final_rms: error_rms[-1]) or list result paths")
        for path in columns.values():
            _split(path)
    normalised.update({"command": command, "base": base, "columns": columns})
    if command != "lti" and robot is not None:
        normalised["robot"] = robot
    p = Plan(command, base, base_dir, points, columns, normalised)
    p.robot = robot
    return p


# ---------------------------------------------------------------------------
# One point


def _robot_file(tree):
    """The perturbed robot parameter file, at a path named by its content
    (the same point writes the same file, on any worker)."""
    import yaml
    text = yaml.safe_dump(tree, sort_keys=False)
    digest = hashlib.sha256(text.encode()).hexdigest()[:20]
    folder = os.path.join(tempfile.gettempdir(), "ilc-sweep-robots")
    os.makedirs(folder, exist_ok=True)
    path = os.path.join(folder, f"robot_{digest}.yaml")
    if not os.path.exists(path):
        fd, tmp = tempfile.mkstemp(dir=folder, suffix=".tmp")
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
        os.replace(tmp, path)
    return path


def point_config(p, params):
    """(config or options, base_dir) of the point with these parameters."""
    if p.command == "lti":
        config = copy.deepcopy(p.base)
        for path, value in params.items():
            _assign(config, path, value)
        return config
    options = copy.deepcopy(p.base)
    tree = None
    for path, value in params.items():
        if path.startswith("robot."):
            if tree is None:
                tree = copy.deepcopy(p.robot)
            _assign(tree, path[len("robot."):], value)
        else:
            options[path] = value
    if tree is not None:
        options["params"] = _robot_file(tree)
    return options


def _execute(command, config, base_dir):
    """Runs one point; returns (status, summary or message). Runs on a
    worker: imports ilc there."""
    import ilc
    try:
        if command == "lti":
            result = ilc.lti(config, base_dir=base_dir)
        else:
            options = config
            function = {"simulate": ilc.simulate, "reproduce-paper": ilc.reproduce_paper,
                        "compare": ilc.compare}[command]
            result = function(**options)
        return "ok", dict(result)
    except ilc.ComputationError as e:
        return "failed", str(e)
    except (ValueError, RuntimeError, OSError) as e:
        return "failed", str(e)


def run_point(spec_or_plan, params):
    """The serial call of one point: the command's summary (dict) at these
    parameter values, exactly what the sweep's record holds."""
    p = spec_or_plan if isinstance(spec_or_plan, Plan) else plan(spec_or_plan)
    status, value = _execute(p.command, point_config(p, params), p.base_dir)
    if status != "ok":
        from . import _core
        raise _core.ComputationError(value)
    return value


# ---------------------------------------------------------------------------
# Output folder


def _write_atomic(path, text):
    folder = os.path.dirname(path) or "."
    fd, tmp = tempfile.mkstemp(dir=folder, prefix="." + os.path.basename(path) + ".",
                               suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def _check_out(p, out):
    """Checks DIR (missing, empty, or holding this sweep) and returns the
    records found there (resume). Writes nothing."""
    from . import _core
    marker = os.path.join(out, "sweep.json")
    if os.path.exists(out) and not os.path.isdir(out):
        raise _core.OutputError(f"--out {out} is a file, expected a directory")
    # The folder must be creatable: its nearest existing ancestor a
    # writable directory (checked before a cluster is started).
    ancestor = os.path.dirname(os.path.abspath(out))
    while not os.path.exists(ancestor):
        ancestor = os.path.dirname(ancestor)
    if not os.path.exists(out):
        if not os.path.isdir(ancestor):
            raise _core.OutputError(f"--out {out}: {ancestor} is a file, expected a directory")
        if not os.access(ancestor, os.W_OK | os.X_OK):
            raise _core.OutputError(f"--out {out}: cannot create it in {ancestor} (no permission)")
    if os.path.isdir(out) and os.listdir(out):
        if not os.path.isfile(marker):
            raise SweepError(f"--out {out} holds files that are not a sweep's; choose another "
                             "folder")
        try:
            with open(marker, encoding="utf-8") as f:
                existing = json.load(f)
        except (OSError, ValueError) as e:
            raise SweepError(f"--out {out}: cannot read {marker}: {e}") from None
        if existing.get("fingerprint") != p.fingerprint:
            raise SweepError(f"--out {out} holds another sweep (command "
                             f"{existing.get('spec', {}).get('command')!r}, "
                             f"{existing.get('points')} points, fingerprint "
                             f"{existing.get('fingerprint')}; this one {p.fingerprint}); "
                             "choose another folder")
    done = {}
    for i in range(len(p.points)):
        path = os.path.join(out, "points", p.key(i) + ".json")
        if os.path.isfile(path):
            try:
                with open(path, encoding="utf-8") as f:
                    done[i] = json.load(f)
            except ValueError:
                pass  # cannot happen with atomic writes; run the point again
    return done


def _create_out(p, out):
    """DIR/points/ and DIR/sweep.json (the sweep's fingerprint)."""
    from . import _core
    marker = os.path.join(out, "sweep.json")
    try:
        os.makedirs(os.path.join(out, "points"), exist_ok=True)
        if not os.path.isfile(marker):
            _write_atomic(marker, json.dumps({"fingerprint": p.fingerprint,
                                              "points": len(p.points), "spec": p.spec},
                                             indent=1))
    except OSError as e:
        raise _core.OutputError(f"--out {out}: {e}") from None


def _record(p, index, status, value):
    record = {"key": p.key(index), "index": index, "params": p.points[index]}
    if status == "ok":
        record["status"] = "ok"
        record["result"] = value
    else:
        record["status"] = "failed"
        record["result"] = None
        record["error"] = value
    return record


# ---------------------------------------------------------------------------
# Table and plot


def _numbers(result, columns):
    """{column name: number} of a summary."""
    if result is None:
        return {}
    if columns:
        out = {}
        for name, path in columns.items():
            try:
                value = _lookup(result, path, "the result")
            except SweepError:
                value = None
            out[name] = value if isinstance(value, (int, float)) and not isinstance(
                value, bool) else None
        return out
    out = {}
    for key, value in result.items():
        if isinstance(value, bool) or key.endswith("time_s"):
            continue  # not a result: a flag, a wall time
        if isinstance(value, (int, float)):
            out[key] = value
        elif (isinstance(value, list) and value
              and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value)):
            out[f"{key}[-1]"] = value[-1]
    return out


def table_rows(p, records):
    names = []
    rows = []
    for r in records:
        numbers = _numbers(r["result"], p.columns)
        for n in numbers:
            if n not in names:
                names.append(n)
        rows.append((r, numbers))
    params = list(p.points[0]) if p.points else []
    header = ["point", "status"] + params + names
    lines = []
    for r, numbers in rows:
        lines.append([r["key"], r["status"]] + [json.dumps(r["params"][q]) if isinstance(
            r["params"][q], (list, dict)) else r["params"][q] for q in params]
            + ["" if numbers.get(n) is None else numbers[n] for n in names])
    return header, lines, params, names


def write_table(p, records, out):
    header, lines, params, names = table_rows(p, records)
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(header)
    for line in lines:
        writer.writerow([repr(v) if isinstance(v, float) else v for v in line])
    _write_atomic(os.path.join(out, "table.csv"), buffer.getvalue())
    return header, lines, params, names


def write_plot(p, header, lines, params, names, out):
    """DIR/sweep.png: a Monte Carlo's numbers as histograms; a grid's
    against its first parameter. Returns a one-line report."""
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError as e:
        return f"no plot: {e}"
    shown = names[:4]
    if not shown:
        return "no plot: no result numbers"
    column = {h: i for i, h in enumerate(header)}
    fig, axes = plt.subplots(1, len(shown), figsize=(4.2 * len(shown), 3.4), squeeze=False)
    for ax, name in zip(axes[0], shown):
        values = np.array([np.nan if line[column[name]] == "" else float(line[column[name]])
                           for line in lines])
        if "samples" in p.spec:
            finite = values[np.isfinite(values)]
            ax.hist(finite, bins=max(5, min(40, int(math.sqrt(max(1, finite.size))) * 2)))
            ax.set_xlabel(name)
            ax.set_ylabel("points")
        else:
            first = params[0]
            x = [line[column[first]] for line in lines]
            numeric = all(isinstance(v, (int, float)) for v in x)
            ax.plot(x if numeric else range(len(x)), values, "o-" if len(params) == 1 else "o")
            ax.set_xlabel(first)
            ax.set_ylabel(name)
            if numeric and all(v > 0 for v in x) and max(x) / min(x) > 50:
                ax.set_xscale("log")
        ax.grid(True, alpha=0.3)
    fig.suptitle(f"{p.command} sweep: {len(lines)} points")
    fig.tight_layout()
    fd, tmp = tempfile.mkstemp(dir=out, prefix=".sweep.png.", suffix=".tmp")
    os.close(fd)
    try:
        fig.savefig(tmp, format="png", dpi=90)
        os.replace(tmp, os.path.join(out, "sweep.png"))
    finally:
        plt.close(fig)
        if os.path.exists(tmp):
            os.unlink(tmp)
    return "wrote " + os.path.join(out, "sweep.png")


# ---------------------------------------------------------------------------
# The sweep


def _package_parent():
    return os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


# Whether the user's environment set glibc's trim threshold (captured before
# a Nanny of this process can set it, see _keep_malloc_dynamic).
_USER_MALLOC_TRIM = os.environ.get("MALLOC_TRIM_THRESHOLD_")


def _keep_malloc_dynamic():
    """Dask's Nanny starts worker processes with MALLOC_TRIM_THRESHOLD_=65536
    (distributed.nanny.pre-spawn-environ, to hand memory back to the OS) and
    sets it in this process's environment too. Any such setting turns off
    glibc's dynamic mmap threshold (mallopt(3), M_MMAP_THRESHOLD), so every
    allocation above 128 kB of a point's C++ run is mapped and unmapped
    again: page faults on every touch. Measured on an LTI point with 88,584
    samples a trial: 0.35 s CPU a run without it, 0.65 s with it. The
    workers of the sweep's own LocalCluster start without it (unless the
    user's environment sets it); an existing cluster's workers are
    configured by whoever started them (docs/python.md)."""
    import dask
    environ = dict(dask.config.get("distributed.nanny.pre-spawn-environ", default={}) or {})
    if _USER_MALLOC_TRIM is None:
        environ.pop("MALLOC_TRIM_THRESHOLD_", None)
        os.environ.pop("MALLOC_TRIM_THRESHOLD_", None)
    dask.config.set({"distributed.nanny.pre-spawn-environ": environ})


def _connect(workers, scheduler, timeout=5.0):
    """(client, cluster or None). Worker processes of a LocalCluster get
    OPENBLAS_NUM_THREADS=1, one thread each and this package on their path."""
    import logging
    os.environ["OPENBLAS_NUM_THREADS"] = "1"
    os.environ["OMP_NUM_THREADS"] = "1"
    # Dask's INFO lines (e.g. purging the folders of a stopped sweep's
    # workers) are not the sweep's progress; read by the worker processes.
    os.environ.setdefault("DASK_LOGGING__DISTRIBUTED", "warning")
    parent = _package_parent()
    paths = os.environ.get("PYTHONPATH", "").split(os.pathsep) if os.environ.get(
        "PYTHONPATH") else []
    if parent not in paths:
        os.environ["PYTHONPATH"] = os.pathsep.join([parent] + paths)
    from distributed import Client, LocalCluster
    logging.getLogger("distributed").setLevel(logging.WARNING)
    if scheduler is not None:
        try:
            client = Client(scheduler, timeout=f"{timeout}s")
        except Exception as e:
            raise SweepError(f"--scheduler {scheduler}: cannot connect: {e}") from None
        return client, None
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int)
                                or workers < 1):
        raise SweepError(f"--workers must be an integer >= 1, got {workers!r}")
    n = workers or os.cpu_count() or 1
    _keep_malloc_dynamic()
    cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                           dashboard_address=":0", silence_logs=logging.ERROR,
                           env={"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1",
                                "PYTHONPATH": os.environ["PYTHONPATH"]})
    return Client(cluster), cluster


def sweep(spec, workers=None, scheduler=None, out=None, progress=None, on_record=None,
          client=None, connect_timeout=5.0):
    """Runs every point of `spec` (a dict or a JSON/YAML file, see the
    module comment) on Dask and returns one record per point, in point
    order: {"params": {path: value}, "result": summary} (failed points:
    result None and "error"). `workers`: the LocalCluster's worker
    processes (default: one per core); `scheduler`: the address of an
    existing cluster instead; `client`: an existing distributed.Client.
    With `out` the records are written to out/points/ as they arrive, the
    points already recorded there are not run again, and out/table.csv and
    out/sweep.png follow. `progress(done, total, failed)` and
    `on_record(record)` are called by the client as records arrive; a
    scheduler that does not answer within `connect_timeout` seconds is an
    error."""
    p = plan(spec)
    out = None if out is None else os.fspath(out)
    done = _check_out(p, out) if out is not None else {}
    records = dict(done)
    todo = [i for i in range(len(p.points)) if i not in records]
    failed = sum(1 for r in records.values() if r["status"] != "ok")
    if progress:
        progress(len(records), len(p.points), failed)
    if todo:
        own = client is None
        cluster = None
        if own:
            client, cluster = _connect(workers, scheduler, connect_timeout)
        try:
            if out is not None:
                _create_out(p, out)
            from distributed import as_completed
            futures = {}
            for i in todo:
                future = client.submit(_execute, p.command, point_config(p, p.points[i]),
                                       p.base_dir, key=f"ilc-{p.fingerprint}-{p.key(i)}",
                                       pure=False)
                futures[future] = i
            for future in as_completed(futures):
                i = futures[future]
                if i in records:
                    continue  # a point is recorded once
                try:
                    status, value = future.result()
                except Exception as e:  # the task itself was lost (e.g. KilledWorker)
                    status, value = "failed", f"{type(e).__name__}: {e}"
                record = _record(p, i, status, value)
                if out is not None:
                    path = os.path.join(out, "points", p.key(i) + ".json")
                    if not os.path.exists(path):
                        try:
                            _write_atomic(path, json.dumps(record, indent=1))
                        except OSError as e:
                            from . import _core
                            raise _core.OutputError(f"--out {out}: {path}: {e}") from None
                records[i] = record
                failed += status != "ok"
                if on_record:
                    on_record(record)
                if progress:
                    progress(len(records), len(p.points), failed)
        finally:
            if own:
                client.close()
                if cluster is not None:
                    cluster.close()
    ordered = [records[i] for i in range(len(p.points))]
    if out is not None:
        _create_out(p, out)
        try:
            header, lines, params, names = write_table(p, ordered, out)
            write_plot(p, header, lines, params, names, out)
        except OSError as e:
            from . import _core
            raise _core.OutputError(f"--out {out}: {e}") from None
    result = []
    for r in ordered:
        item = {"params": r["params"], "result": r["result"]}
        if r["status"] != "ok":
            item["error"] = r["error"]
        result.append(item)
    return result


# ---------------------------------------------------------------------------
# Command line


def main(argv=None):
    import argparse
    parser = argparse.ArgumentParser(
        prog="ilc sweep",
        description="Run a parameter sweep (grid or Monte Carlo) of lti, simulate, "
                    "reproduce-paper or compare on Dask: DIR/points/*.json, DIR/table.csv, "
                    "DIR/sweep.png")
    parser.add_argument("spec", help="sweep specification (YAML or JSON)")
    parser.add_argument("--out", "-o", required=True, help="output directory (resumed if it "
                        "holds this sweep)")
    parser.add_argument("--workers", type=int, default=None,
                        help="worker processes of the local cluster (default: one per core)")
    parser.add_argument("--scheduler", default=None,
                        help="address of an existing Dask scheduler instead of a local cluster")
    parser.add_argument("--quiet", "-q", action="store_true", help="no progress on stderr")
    try:
        args = parser.parse_args(argv)
    except SystemExit as e:
        return 0 if e.code == 0 else 1
    from . import _core
    start = time.monotonic()
    last = [0.0]

    def progress(done, total, failed):
        now = time.monotonic()
        if args.quiet or (now - last[0] < 0.5 and done < total):
            return
        last[0] = now
        sys.stderr.write(f"sweep: {done}/{total} points, {failed} failed, "
                         f"{now - start:.1f} s\n")
        sys.stderr.flush()
    try:
        if args.workers is not None and args.workers < 1:
            raise SweepError(f"--workers must be >= 1, got {args.workers}")
        records = sweep(args.spec, workers=args.workers, scheduler=args.scheduler,
                        out=args.out, progress=progress)
    except _core.OutputError as e:
        sys.stderr.write(f"ilc sweep: error: {e}\n")
        return 3
    except ValueError as e:
        sys.stderr.write(f"ilc sweep: error: {e}\n")
        return 1
    except OSError as e:
        sys.stderr.write(f"ilc sweep: error: {e}\n")
        return 3
    failed = [r for r in records if "error" in r]
    print(f"{len(records)} points, {len(failed)} failed; wrote "
          f"{os.path.join(args.out, 'table.csv')}, {os.path.join(args.out, 'sweep.png')}, "
          f"{os.path.join(args.out, 'points')}/")
    for r in failed[:10]:
        print(f"failed: {r['params']}: {r['error']}")
    return 2 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
