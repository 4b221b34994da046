"""A linearized model: state-space matrices with named states, inputs and outputs (its Bode
plot: `flexlink.viz.bode.bode_plot(lm, path=...)`).

    ẋ = A x + B u,   y = C x + D u

x = (δη, δη̇): the independent coordinates' deviations and their rates (`flexlink.linearize`),
u the named inputs' deviations, y the named outputs' deviations from their values y0 at the
state linearized about. Along a trajectory the matrices carry a leading time axis (one model
per saved time, `LinearModel.at(k)` picks one).

Written to and read from NetCDF (`write`, `read_linear_model`): variables A (state, state_in),
B (state, input), C (output, state), D (output, input) (with a leading ``time`` axis along a
trajectory), the names on the coordinates ``state``, ``input``, ``output`` and their units as
``state_units``, ``input_units``, ``output_units``, ``y0``, the state q, q̇, q̈ linearized
about (``coordinate``), and attributes ``about``, ``t``.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

__all__ = ["LinearModel", "read_linear_model", "control_names"]


@dataclass
class LinearModel:
    """ẋ = A x + B u, y = C x + D u (module doc).

    A (n_x, n_x) [1/s, ...], B (n_x, n_u), C (n_y, n_x), D (n_y, n_u), each with a leading
    time axis along a trajectory; state_names/units (n_x,): δη then δη̇ of the independent
    coordinates ("crank", "beam.node8.uy", "d/dt beam.node8.uy"); input_names/units (n_u,);
    output_names/units (n_y,); y0 (n_y,) the outputs at the state; t: time [s] (an array along
    a trajectory); q, qd, qdd: the state (n_full,) linearized about ((n_t, n_full) along a
    trajectory); coordinate_names (n_full,); about: what that state is, in words.
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    state_names: tuple
    state_units: tuple
    input_names: tuple
    input_units: tuple
    output_names: tuple
    output_units: tuple
    y0: np.ndarray
    t: float | np.ndarray = 0.0
    q: np.ndarray | None = None
    qd: np.ndarray | None = None
    qdd: np.ndarray | None = None
    coordinate_names: tuple = ()
    about: str = ""
    extra: dict = field(default_factory=dict)

    @property
    def along_trajectory(self) -> bool:
        """Whether the matrices have a leading time axis."""
        return np.ndim(self.A) == 3

    @property
    def n_states(self) -> int:
        return int(np.shape(self.A)[-1])

    def at(self, k: int) -> "LinearModel":
        """The model at saved time k of a trajectory (itself for a single model)."""
        if not self.along_trajectory:
            return self
        pick = (lambda x: None if x is None else np.asarray(x)[k])
        return replace(self, A=self.A[k], B=self.B[k], C=self.C[k], D=self.D[k],
                       y0=self.y0[k], t=float(np.asarray(self.t)[k]), q=pick(self.q),
                       qd=pick(self.qd), qdd=pick(self.qdd))

    def _single(self, what: str) -> None:
        if self.along_trajectory:
            raise ValueError(f"{what} takes one linear model; this one has "
                             f"{np.shape(self.A)[0]} (one per saved time): pick one with "
                             ".at(k)")

    def eigenvalues(self) -> np.ndarray:
        """Eigenvalues s of A [1/s] (for every time along a trajectory)."""
        return np.linalg.eigvals(self.A)

    def frequency_response(self, omega) -> np.ndarray:
        """G(iω) = C (iω I − A)⁻¹ B + D at the angular frequencies omega [rad/s]: complex
        array (n_y, n_u, n_ω), in output unit per input unit."""
        self._single("frequency_response")
        w = np.atleast_1d(np.asarray(omega, dtype=float))
        n = self.n_states
        out = np.empty((len(self.output_names), len(self.input_names), w.size), complex)
        eye = np.eye(n)
        for k, wk in enumerate(w):
            out[:, :, k] = self.C @ np.linalg.solve(1j * wk * eye - self.A, self.B) + self.D
        return out

    def to_scipy(self):
        """The model as a `scipy.signal.StateSpace` (continuous time)."""
        import scipy.signal
        self._single("to_scipy")
        return scipy.signal.StateSpace(self.A, self.B, self.C, self.D)

    def to_control(self):
        """The model as a python-control `control.StateSpace` with the state, input and
        output names; python-control takes no '.' in a signal name, so each '.' becomes '_'
        ('tip_load.y' → 'tip_load_y', `control_names`). Needs python-control
        (``pip install control``)."""
        self._single("to_control")
        try:
            import control
        except ImportError:
            raise ImportError("LinearModel.to_control needs python-control: pip install "
                              "control (or use LinearModel.to_scipy())") from None
        return control.ss(self.A, self.B, self.C, self.D,
                          states=control_names(self.state_names),
                          inputs=control_names(self.input_names),
                          outputs=control_names(self.output_names),
                          name="flexlink_linear_model")

    def to_dataset(self):
        """The model as an xarray Dataset (module doc)."""
        import xarray as xr
        tdim = ("time",) if self.along_trajectory else ()
        coords = {"state": list(self.state_names), "state_in": list(self.state_names),
                  "input": list(self.input_names), "output": list(self.output_names)}
        if self.along_trajectory:
            coords["time"] = np.asarray(self.t, dtype=float)
        dv = {"A": (tdim + ("state", "state_in"), np.asarray(self.A)),
              "B": (tdim + ("state", "input"), np.asarray(self.B)),
              "C": (tdim + ("output", "state"), np.asarray(self.C)),
              "D": (tdim + ("output", "input"), np.asarray(self.D)),
              "y0": (tdim + ("output",), np.asarray(self.y0)),
              "state_units": (("state",), np.asarray(self.state_units, dtype=str)),
              "input_units": (("input",), np.asarray(self.input_units, dtype=str)),
              "output_units": (("output",), np.asarray(self.output_units, dtype=str))}
        if self.q is not None:
            coords["coordinate"] = list(self.coordinate_names)
            for k in ("q", "qd", "qdd"):
                dv[k] = (tdim + ("coordinate",), np.asarray(getattr(self, k)))
        ds = xr.Dataset(dv, coords=coords)
        ds.attrs.update({"about": self.about, "t": -1.0 if self.along_trajectory
                         else float(self.t), "flexlink_kind": "linear_model",
                         "equations": "dx/dt = A x + B u, y = C x + D u"})
        for k, v in self.extra.items():
            ds.attrs[k] = v
        return ds

    def write(self, path) -> Path:
        """Write the model to a NetCDF file (module doc); returns the path."""
        path = Path(path)
        self.to_dataset().to_netcdf(path)
        return path


def control_names(names) -> list[str]:
    """The signal names python-control accepts for flexlink names: '.' → '_' (a name that
    then repeats gets '_2', '_3', ... appended)."""
    out, seen = [], {}
    for n in names:
        c = str(n).replace(".", "_")
        seen[c] = seen.get(c, 0) + 1
        out.append(c if seen[c] == 1 else f"{c}_{seen[c]}")
    return out


def read_linear_model(path) -> LinearModel:
    """Read a `LinearModel` written by `LinearModel.write`."""
    import xarray as xr
    with xr.open_dataset(path) as ds:
        ds = ds.load()
    if ds.attrs.get("flexlink_kind") != "linear_model":
        raise ValueError(f"{path} is not a flexlink linear model (no A, B, C, D written by "
                         "LinearModel.write)")
    traj = "time" in ds.dims
    names = (lambda k: tuple(str(x) for x in ds[k].values))
    get = (lambda k: np.asarray(ds[k].values) if k in ds else None)
    return LinearModel(get("A"), get("B"), get("C"), get("D"), names("state"),
                       names("state_units"), names("input"), names("input_units"),
                       names("output"), names("output_units"), get("y0"),
                       t=np.asarray(ds["time"].values) if traj else float(ds.attrs["t"]),
                       q=get("q"), qd=get("qd"), qdd=get("qdd"),
                       coordinate_names=names("coordinate") if "coordinate" in ds else (),
                       about=str(ds.attrs.get("about", "")))
