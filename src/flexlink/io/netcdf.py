"""Results as NetCDF-4 files, written atomically."""
from __future__ import annotations

import os
import tempfile
from pathlib import Path


def _temp_prefix(path: Path) -> str:
    return f".{path.name}.pid{os.getpid()}."


def remove_stale_temps(path: Path) -> list[Path]:
    """Remove the hidden temp files ``.<name>.pid<PID>.*.tmp`` next to `path` that a killed
    writer left behind (those whose process no longer runs). Returns the removed paths."""
    path = Path(path)
    removed = []
    folder = path.parent if str(path.parent) else Path(".")
    for tmp in folder.glob(f".{path.name}.pid*.tmp"):
        try:
            pid = int(tmp.name[len(path.name) + 5:].split(".", 1)[0])
        except ValueError:
            continue
        if pid == os.getpid():
            continue
        try:
            os.kill(pid, 0)
            continue              # its writer still runs
        except ProcessLookupError:
            pass
        except PermissionError:
            continue
        try:
            tmp.unlink()
            removed.append(tmp)
        except OSError:
            pass
    return removed


def _default_mode(tmp) -> None:
    """Give a temp file the permissions a plain new file would get (0666 less the umask):
    mkstemp creates it readable by its owner only."""
    mask = None
    try:  # read without changing it (os.umask sets the process-wide mask while it reads)
        with open("/proc/self/status") as fh:
            for line in fh:
                if line.startswith("Umask:"):
                    mask = int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    if mask is None:
        mask = os.umask(0o022)
        os.umask(mask)
    os.chmod(tmp, 0o666 & ~mask)


def atomic_write_bytes(path: Path, data: bytes) -> None:
    """Write `data` to `path` atomically: temp file in the same folder, fsync, os.replace."""
    path = Path(path)
    remove_stale_temps(path)
    fd, tmp = tempfile.mkstemp(prefix=_temp_prefix(path), suffix=".tmp", dir=path.parent or ".")
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        _default_mode(tmp)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def _clean_attrs(attrs: dict) -> dict:
    out = {}
    for k, v in attrs.items():
        if isinstance(v, bool):
            v = int(v)
        elif v is None:
            v = ""
        elif isinstance(v, (list, tuple)) and v and all(isinstance(x, str) for x in v):
            v = ", ".join(v)
        out[k] = v
    return out


def write_results(ds, path) -> Path:
    """Write an xarray Dataset as NetCDF-4 (netCDF4 library) to `path` atomically: a temp file in the
    same folder is written, fsync'ed and renamed over `path`, so a crash never leaves a
    half-written results file; temp files of writers killed earlier are removed first.
    Returns the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    ds = ds.copy()
    ds.attrs = _clean_attrs(ds.attrs)
    for v in ds.variables.values():
        v.attrs = _clean_attrs(v.attrs)
    remove_stale_temps(path)
    fd, tmp = tempfile.mkstemp(prefix=_temp_prefix(path), suffix=".tmp", dir=path.parent)
    os.close(fd)
    try:
        ds.to_netcdf(tmp, engine="netcdf4", format="NETCDF4")
        with open(tmp, "rb+") as fh:
            os.fsync(fh.fileno())
        _default_mode(tmp)
        os.replace(tmp, path)
        try:  # make the rename durable
            dfd = os.open(path.parent, os.O_RDONLY)
            try:
                os.fsync(dfd)
            finally:
                os.close(dfd)
        except OSError:
            pass
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return path


def load_results(path):
    """Read a results file written by `write_results` into memory (xarray Dataset; the file is
    closed afterwards)."""
    import xarray as xr

    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"no results file {str(path)!r}")
    return xr.load_dataset(path, engine="netcdf4")
