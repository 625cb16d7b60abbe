"""Type stubs of ``ppsmc._native``, the Rust extension module (PyO3) behind ``ppsmc``."""

from __future__ import annotations

import os
from typing import Any, Callable, Dict, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]
ArrayLike = npt.ArrayLike
"""Any float64 array-like: a NumPy array (contiguous float64 takes the fast path), a list, ..."""
Ref = Union[ArrayLike, Tuple[ArrayLike, ArrayLike, ArrayLike]]
"""``q_d`` alone (then ``dq_d = ddq_d = 0``), a ``(3, n)`` array of rows ``q_d, dq_d, ddq_d``,
or a tuple of the three."""
Source = Union[str, "os.PathLike[str]"]
"""TOML text, or a path: an ``os.PathLike``, or a ``str`` without a newline that ends in
``.toml`` or names an existing file."""
PathLike = Union[str, "os.PathLike[str]"]

__version__: str
MAX_JOINTS: int
"""Largest joint count a scenario can have (dual-motor joints: twice as many coordinates)."""

class ScenarioError(ValueError):
    """A scenario (or sweep) document that could not be read, is invalid, or could not run.

    ``str(e)`` is the Rust message ``file:line:col: field `path`: cause``.
    """

    field: Optional[str]
    """The offending field's TOML path, e.g. ``"controller.observer.alpha"``."""
    line: Optional[int]
    """1-based line in the text (None for a dict)."""
    column: Optional[int]
    """1-based column in the text."""
    file: Optional[str]
    """The file read, if any."""
    message: str
    """The whole message, as ``str(e)``."""
    cause: str
    """The message without file, line and field."""

class ControlError(RuntimeError):
    """A controller step (or start) that the controller refused; its state is unchanged."""

    kind: str
    """``"non_finite"``, ``"part_non_finite"``, ``"funnel_collapsed"``,
    ``"initial_error_outside_funnel"``, ``"initial_rate_outside_funnel"``,
    ``"inertia_not_positive_definite"`` or ``"not_started"``."""
    signal: Optional[str]
    """The non-finite input: ``"q"``, ``"dq"``, ``"q_d"``, ``"dq_d"``, ``"ddq_d"`` or ``"t"``."""
    joint: Optional[int]
    """0-based joint (coordinate) index."""
    part: Optional[str]
    """The part that produced a non-finite value (``"reaching law"``, ...)."""
    message: str
    """As ``str(e)``."""

class SweepError(RuntimeError):
    """Sweep results that do not belong together, or sweep output that could not be written."""

    message: str

class Scenario:
    """A validated scenario: one closed-loop run of any robot (``docs/scenarios.md``).

    Every field is optional except what a plant kind needs; an empty document is the paper's
    Section 4.1 scenario with the proposed controller.
    """

    @staticmethod
    def from_toml(source: Source) -> Scenario:
        """A scenario from TOML text or a file. Relative paths in a file (a URDF) are relative
        to its directory, in text to the working directory. Raises ``ScenarioError``."""
    @staticmethod
    def load(path: PathLike) -> Scenario:
        """A scenario from a file. Raises ``ScenarioError``."""
    @staticmethod
    def from_dict(doc: Mapping[str, Any], base_dir: Optional[PathLike] = None) -> Scenario:
        """A scenario from a dict of the files' schema (nested dicts for tables, lists for
        arrays; NumPy values accepted); relative paths against ``base_dir``. Raises
        ``ScenarioError`` naming the field (``line`` None)."""
    @property
    def name(self) -> str:
        """Name in summaries and file names."""
    @property
    def label(self) -> str:
        """The controller's name in summaries."""
    @property
    def joints(self) -> int:
        """Joints of the plant."""
    @property
    def coordinates(self) -> int:
        """Coordinates the controller sees (twice the joints for dual-motor joints)."""
    @property
    def file(self) -> Optional[str]:
        """The file it was read from."""
    @property
    def base_dir(self) -> str:
        """The directory relative paths are resolved against."""
    def to_dict(self) -> Dict[str, Any]:
        """The document (without ``[sweep]``) as a dict."""
    def to_toml(self) -> str:
        """The document as TOML text."""
    def with_field(self, path: str, value: Any, *, replace: bool = False) -> Scenario:
        """The same scenario with the value at a TOML path set (``"sim.duration"``,
        ``"plant.friction[0].coulomb"``), checked again. A dict is merged into the table there
        (other keys stay: ``with_field("controller", {"kind": "ladrc"})`` keeps
        ``[controller.model]``); ``replace=True`` replaces the table as a whole. Raises
        ``ScenarioError``."""
    @property
    def joint_names(self) -> List[str]:
        """The joints' names in the controller's order (a URDF's moving joints base to tip,
        else ``joint1``, ``joint2``, ...; dual-motor coordinates: primaries, then auxiliaries)."""
    @property
    def torque_limits(self) -> FloatArray:
        """The torque limit (N·m) per coordinate, in the controller's order."""
    @property
    def scoring_funnel(self) -> Dict[str, Any]:
        """The funnel runs are scored against: ``a``, ``mu0``, ``mu``, ``epsilon`` (per joint),
        ``start`` (s)."""
    def scoring_bound(self, t: Sequence[float]) -> FloatArray:
        """``epsilon_i * rho(t - start)`` at the times ``t``: ``(len(t), joints)``."""
    def controller(self) -> Controller:
        """A fresh controller of this scenario, to step from Python."""
    def reference(self, t: float) -> Tuple[FloatArray, FloatArray, FloatArray]:
        """``(q_d, dq_d, ddq_d)`` at ``t``, one entry per joint."""
    def run(self, *, csv: Optional[PathLike] = None) -> RunResult:
        """Runs and scores the scenario (the GIL is released). ``csv``: the destination of a
        streamed trace (``[output] trace = "csv"``). Raises ``ScenarioError``."""
    def design(self, *, verify_runs: Optional[int] = None) -> Dict[str, Any]:
        """The controller designed from the file's ``[design]`` statement (``docs/design.md``):
        ``controller`` (the adopted law, ``adopted``: ``"designed"`` or ``"hardened"``), ``ladrc``, ``hardened`` (the hardened paper law with its bounds from the
        statement), ``funnel``, ``enforced_funnel``, ``keeps``, ``certificate``,
        ``rows``, ``purchases``, ``why``, ``how``, ``warnings``, ``text``, ``scenario`` (this
        scenario with the designed controller) and ``verification`` (``None`` with
        ``verify_runs=0``). Raises ``ScenarioError``."""

class RunResult:
    """One finished run: signals as NumPy arrays ``(samples, coordinates)``, and the scores."""

    @property
    def t(self) -> FloatArray:
        """Sample times (s), ``(samples,)``."""
    @property
    def q(self) -> FloatArray:
        """True positions (rad)."""
    @property
    def dq(self) -> FloatArray:
        """True velocities (rad/s)."""
    @property
    def q_d(self) -> FloatArray:
        """Desired positions."""
    @property
    def e(self) -> FloatArray:
        """Tracking error ``q - q_d``."""
    @property
    def tau(self) -> FloatArray:
        """Applied (held) torque (N·m)."""
    @property
    def estimate(self) -> FloatArray:
        """The controller's disturbance estimate (NaN without an estimator)."""
    @property
    def estimates(self) -> FloatArray:
        """The same as ``estimate``."""
    @property
    def bound(self) -> FloatArray:
        """The funnel the controller reports, ``epsilon_i * rho(t)`` (inf without one)."""
    @property
    def scoring_bound(self) -> FloatArray:
        """The bound the run was scored against at each sample, ``(samples, joints)``:
        ``metrics["bound_violations"]`` counts ``|e_i| >=`` it (also for a baseline)."""
    @property
    def scoring_funnel(self) -> Dict[str, Any]:
        """The funnel the run was scored against (see ``Scenario.scoring_funnel``)."""
    @property
    def controlled(self) -> npt.NDArray[np.bool_]:
        """Whether the controller ran at each sample."""
    @property
    def signals(self) -> Dict[str, FloatArray]:
        """Further signals by name (``s1``, ``s2``, ``gain``, ``phi``, ...)."""
    def arrays(self) -> Dict[str, npt.NDArray[Any]]:
        """Every signal in one dict."""
    @property
    def metrics(self) -> Dict[str, Any]:
        """The run's ``summary.json`` entry (``rmse``, ``bound_violations``, ...; NaN as None)."""
    def summary_json(self) -> str:
        """``summary.json`` of this run, byte for byte as ``ppsmc run`` writes it."""
    def trace_csv(self, every: int = 1) -> str:
        """The CSV trace of ``ppsmc run``, every ``every``-th sample."""
    def write_figures(self, directory: PathLike) -> List[str]:
        """Writes the standard SVG figures; returns their paths."""
    @property
    def diverged(self) -> bool:
        """The run stopped early."""
    @property
    def diverged_at(self) -> Optional[float]:
        """When it stopped early."""
    @property
    def lost_samples(self) -> int:
        """Samples the faulty fieldbus lost."""
    @property
    def joints(self) -> int:
        """Joints of the plant."""
    @property
    def coordinates(self) -> int:
        """Coordinates per sample."""

class Controller:
    """A scenario's controller, stepped sample by sample from Python (the Rust step, bit for
    bit). ``n`` below is ``coordinates``. A controller belongs to the thread that made it."""

    @staticmethod
    def from_toml(source: Source) -> Controller:
        """The controller of a scenario document (TOML text or a file)."""
    @staticmethod
    def from_dict(doc: Mapping[str, Any], base_dir: Optional[PathLike] = None) -> Controller:
        """The controller of a scenario dict."""
    @property
    def coordinates(self) -> int:
        """Coordinates (joints, or motors of dual-motor joints: primaries, then auxiliaries)."""
    @property
    def period(self) -> float:
        """The sampling period ``Ts`` (s) it was built for."""
    @property
    def label(self) -> str:
        """The controller's name."""
    @property
    def started(self) -> bool:
        """``start`` was called since construction or ``reset``."""
    def start(self, t: float, ref: Ref, q: ArrayLike, dq: ArrayLike) -> None:
        """Initialises from the first sample. Raises ``ControlError`` (e.g. the initial error
        outside the funnel) or ``ValueError`` (lengths)."""
    def update(self, t: float, ref: Ref, q: ArrayLike, dq: ArrayLike) -> FloatArray:
        """One step: the torque per coordinate (a new array). Raises ``ControlError`` for a
        refused step (state unchanged) or ``ValueError`` (lengths)."""
    def update_into(self, out: FloatArray, t: float, ref: Ref, q: ArrayLike, dq: ArrayLike) -> None:
        """``update`` writing into ``out`` (contiguous float64, ``n`` entries)."""
    def reset(self) -> None:
        """Back to the constructed state."""
    def telemetry(self) -> Dict[str, FloatArray]:
        """The last step's ``estimate``, ``bound`` and the controller's own signals."""

class Sweep:
    """A scenario with a ``[sweep]`` table; run ``i`` depends on ``(seed, i)`` only. Pickles."""

    @staticmethod
    def from_toml(source: Source) -> Sweep:
        """A sweep from TOML text or a file. Raises ``ScenarioError``."""
    @staticmethod
    def load(path: PathLike) -> Sweep:
        """A sweep from a file."""
    @staticmethod
    def from_dict(doc: Mapping[str, Any], base_dir: Optional[PathLike] = None) -> Sweep:
        """A sweep from a dict with a ``"sweep"`` entry."""
    def replace(self, *, runs: Optional[int] = None, seed: Optional[int] = None) -> Sweep:
        """The same sweep with ``runs``/``seed`` replaced."""
    @property
    def runs(self) -> int:
        """Draws (each with every contender)."""
    @property
    def seed(self) -> int:
        """Master seed."""
    @property
    def contenders(self) -> List[str]:
        """Contender names, in order."""
    @property
    def params(self) -> List[str]:
        """Swept parameter names, in draw order."""
    @property
    def scenario(self) -> Scenario:
        """The nominal scenario."""
    @property
    def fingerprint(self) -> str:
        """Shared by the shards of one sweep."""
    def shard_range(self, shard: Optional[Tuple[int, int]] = None) -> range:
        """Run indices of shard ``(k, n)``: ``[k*runs//n, (k+1)*runs//n)``."""
    def draw(self, index: int) -> Dict[str, float]:
        """The swept values of run ``index``."""
    def run(self, shard: Optional[Tuple[int, int]] = None, *, threads: Optional[int] = None) -> SweepResult:
        """Runs the sweep or one shard (GIL released; ``threads`` default: every core)."""
    def run_to_dir(
        self,
        out: PathLike,
        shard: Optional[Tuple[int, int]] = None,
        *,
        force: bool = False,
        threads: Optional[int] = None,
    ) -> SweepResult:
        """Runs into the folder ``out`` like ``ppsmc sweep --out``: streamed, a partial run of
        the same sweep resumed, other results refused unless ``force``; the result read back."""
    def open_sharded(
        self, out: PathLike, shards: Optional[int] = None, *, default: int = 1, force: bool = False
    ) -> Tuple[int, List[int], bool]:
        """Opens ``out`` for this sweep computed as shards elsewhere (another sweep's output
        refused unless ``force``; shards stored earlier of the same count kept). Returns
        ``(n, missing, complete)``."""
    def store_shard(self, out: PathLike, result: SweepResult) -> None:
        """Stores shard ``result`` in ``out`` (idempotent; another sweep's result refused)."""
    def finish_sharded(self, out: PathLike, n: int) -> SweepResult:
        """Merges the ``n`` stored shards into ``out`` (verified, the bytes of ``ppsmc sweep
        --out``); the result read back."""

class SweepResult:
    """Records of a sweep (or shard) and per-contender aggregates. Pickles losslessly; ``==``
    compares every record and aggregate."""

    @property
    def shard(self) -> Tuple[int, int]:
        """``(k, n)``; ``(0, 1)`` for a whole sweep."""
    @property
    def info(self) -> Dict[str, Any]:
        """``sweep.json``'s ``sweep``."""
    @property
    def summaries(self) -> List[Dict[str, Any]]:
        """``sweep.json``'s ``controllers``: per-contender aggregates."""
    @property
    def records(self) -> List[Dict[str, Any]]:
        """Every record: index, seed, controller, values, status, diverged_at, reason,
        violated, metrics, lost_samples."""
    def table(self) -> Dict[str, Any]:
        """The records as columns (those of ``runs.csv``) of NumPy arrays."""
    def runs_csv(self) -> str:
        """``runs.csv``."""
    def to_json(self) -> str:
        """``sweep.json``."""
    def records_jsonl(self) -> str:
        """``records.jsonl`` (lossless)."""
    def manifest_json(self) -> str:
        """``shard.json``."""
    def write_to(self, directory: PathLike) -> None:
        """Writes the four files ``ppsmc sweep`` writes."""
    @staticmethod
    def read_dir(directory: PathLike) -> SweepResult:
        """The result ``ppsmc sweep --out`` wrote into ``directory``, verified."""
    @staticmethod
    def from_parts(shard_json: str, records_jsonl: str) -> SweepResult:
        """A result from its ``shard.json`` and ``records.jsonl`` texts."""
    def __len__(self) -> int: ...
    def __eq__(self, other: object) -> bool: ...

def merge(results: Sequence[SweepResult]) -> SweepResult:
    """Merges shard results (any order; shards ``0..n`` once each) into the whole sweep's
    result: the Rust merge of ``ppsmc merge``. Raises ``SweepError``."""

def register_controller(name: str, factory: Callable[[Dict[str, Any], float, List[float]], Any]) -> None:
    """Registers a controller kind written in Python: ``[controller] kind = name`` builds
    ``factory(params, ts, torque_limit)``; its ``update(t, q_d, dq_d, ddq_d, q, dq)`` returns the
    torque per joint (optional ``start``, ``reset``). In this process only."""

def merge_dirs(dirs: Sequence[PathLike]) -> SweepResult:
    """``ppsmc merge`` of shard output directories. Raises ``SweepError``."""

def _rust_replay(
    scenario: Scenario,
    t: FloatArray,
    q_d: FloatArray,
    dq_d: FloatArray,
    ddq_d: FloatArray,
    q: FloatArray,
    dq: FloatArray,
) -> FloatArray:
    """The scenario's controller stepped in a Rust loop over the samples; torques."""

def _rust_step_ns(
    scenario: Scenario, ref: FloatArray, q: Sequence[float], dq: Sequence[float], iters: int, typed: bool = True
) -> float:
    """Nanoseconds per Rust ``update`` with fixed inputs."""

def _rust_run_seconds(scenario: Scenario, repeats: int) -> List[float]:
    """Wall seconds of ``Scenario::run`` in Rust."""
