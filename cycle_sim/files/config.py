"""Where configuration files live, and safe YAML loading.

Search order for a name such as ``sharp1971``: a path to an existing file;
``$CYCLE_SIM_CONFIG/<kind>/``; the repository's ``config/<kind>/`` (source
checkout or editable install); the package's share directory in the ament
index (a colcon install: ``install/cycle_sim/share/cycle_sim/config``); the
share directory of the prefix the package is installed in (a colcon install
without ament_index_python on the path); ``<sys.prefix>/share/cycle_sim/config``
(a pip install, via setup.py data_files).  One lookup for every kind of file
(machines, tyres, scenarios, sweeps).
"""
import hashlib
import os
import pickle
import sys
from pathlib import Path

import yaml

from cycle_sim.errors import ConfigError

_HERE = Path(__file__).resolve()
_REPO_CONFIG = _HERE.parents[2] / "config"


def _ament_share():
    """share/cycle_sim/config of the ament index (colcon / apt install), or None."""
    try:
        from ament_index_python.packages import PackageNotFoundError, get_package_share_directory
    except ImportError:
        return None
    try:
        return Path(get_package_share_directory("cycle_sim")) / "config"
    except (PackageNotFoundError, ValueError, LookupError, OSError):   # OSError: AMENT_PREFIX_PATH unset
        return None


def _prefix_share():
    """<prefix>/share/cycle_sim/config of the prefix holding this package
    (<prefix>/lib/pythonX.Y/site-packages/cycle_sim/files/config.py), or None."""
    parents = _HERE.parents
    if len(parents) > 5 and parents[2].name in ("site-packages", "dist-packages"):
        return parents[5] / "share" / "cycle_sim" / "config"
    return None


def searched_dirs():
    """Every directory the lookup tries, in order (present or not)."""
    dirs = []
    env = os.environ.get("CYCLE_SIM_CONFIG")
    if env:
        dirs.append(Path(env))
    dirs.append(_REPO_CONFIG)
    for d in (_ament_share(), _prefix_share()):
        if d is not None:
            dirs.append(d)
    dirs.append(Path(sys.prefix) / "share" / "cycle_sim" / "config")
    unique = []
    for d in dirs:
        if d not in unique:
            unique.append(d)
    return unique


def config_dirs():
    """The config directories that exist, in search order."""
    return [d for d in searched_dirs() if d.is_dir()]


def config_dir():
    """The first config directory (where a new file of the project's own would go)."""
    dirs = config_dirs()
    return dirs[0] if dirs else searched_dirs()[0]


def not_found(kind, text):
    """The ConfigError of a name that is in no config directory: the known names
    and, when there are none, where the lookup looked."""
    names = list_names(kind)
    if names:
        return ConfigError(f"unknown {kind[:-1]} {text!r}: expected one of {', '.join(names)}, "
                           "or a path to a YAML file")
    where = ", ".join(str(d / kind) for d in searched_dirs())
    return ConfigError(f"unknown {kind[:-1]} {text!r}: no {kind} files in {where} "
                       "(set CYCLE_SIM_CONFIG to a config directory), or give a path to a YAML file")


def list_names(kind):
    """Stems of the YAML files of one kind (machines, tyres, scenarios, sweeps)."""
    names = set()
    for d in config_dirs():
        names.update(p.stem for p in (d / kind).glob("*.yaml"))
    return sorted(names)


def resolve(name_or_path, kind):
    """Path of a config file given its stem or a path; ConfigError if none."""
    text = str(name_or_path)
    path = Path(text)
    if path.suffix in (".yaml", ".yml") or os.sep in text:
        if path.is_file():
            return path
        raise ConfigError(f"{kind[:-1]} file {text!r} does not exist")
    for d in config_dirs():
        candidate = d / kind / f"{text}.yaml"
        if candidate.is_file():
            return candidate
    raise not_found(kind, text)


# parsed files by content: sweeps rebuild a model per point and the pure-Python
# YAML parser was four fifths of a 60-point SL2001 root locus (issue 9)
_PARSED = {}


def load_yaml(path):
    """yaml.safe_load of a file (no object construction), errors naming the file.

    Each call returns a fresh copy (callers may edit it); files are parsed once
    per content (the cache key is the file's bytes, so an edited file is re-read).
    """
    try:
        raw = Path(path).read_bytes()
    except OSError as err:
        raise ConfigError(f"{path}: cannot read: {err.strerror}") from None
    key = (str(path), hashlib.sha1(raw).digest())
    hit = _PARSED.get(key)
    if hit is not None:
        return pickle.loads(hit)
    data = _parse_yaml(path, raw)
    if len(_PARSED) > 256:
        _PARSED.clear()
    _PARSED[key] = pickle.dumps(data, protocol=4)
    return data


def _parse_yaml(path, raw):
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as err:
        raise ConfigError(f"{path}: not UTF-8 text (byte {err.start})") from None
    try:
        # libyaml's parser where PyYAML was built with it (the wheels are):
        # the same safe loading, ~10x faster than the pure-Python one
        data = yaml.load(text, Loader=getattr(yaml, "CSafeLoader", yaml.SafeLoader))
    except yaml.YAMLError as err:
        mark = getattr(err, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(err, "problem", None) or str(err).splitlines()[0]
        raise ConfigError(f"{path}: invalid YAML{where}: {problem}") from None
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: expected a mapping at the top level, got {type(data).__name__}")
    return data
