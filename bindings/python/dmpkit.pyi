"""Dynamical Movement Primitives (Ijspeert, Nakanishi, Hoffmann, Pastor & Schaal 2013)
on the Rust core of dmpkit: DiscreteDMP (point attractor) and RhythmicDMP (limit cycle);
CartesianDMP for a position + unit quaternion pose (docs/MODEL.md §14).

Arrays are float64 numpy arrays; inputs may be numpy arrays of any real dtype, lists or
tuples. Wrong shapes, NaN/inf and bad values raise ValueError; wrong types raise
TypeError. Library errors (e.g. an unstable dt) are ValueError.
"""

from typing import (
    Any,
    Callable,
    Dict,
    List,
    Literal,
    Optional,
    Sequence as _Sequence,
    Tuple,
    Union,
    final,
    overload,
)

import numpy as np
import numpy.typing as npt

__version__: str

_ArrayLike = npt.ArrayLike
_FloatArray = npt.NDArray[np.float64]
_Demo = Tuple[_ArrayLike, _ArrayLike]
_Scaling = Literal["goal_offset", "normalized", "amplitude"]
_ScalingOption = Literal["auto", "goal_offset", "normalized", "amplitude"]
# a filter gain alpha > 0; True = the paper's alpha_z / 2; None, False or 0 = off
_Gain = Union[float, bool, None]

@final
class DiscreteDMP:
    """Discrete (point-attractor) DMP, eqs. 2.1-2.4.

    n_dims: degrees of freedom D; n_basis: Gaussian kernels per DOF N; dt: integration
    step (s), demonstrations are resampled to it; alpha_z: spring gain (beta_z defaults
    to alpha_z / 4, alpha_x to 3); integrator: "exponential" (the default: the
    spring-damper solved exactly over each step), "euler" (the paper's) or "rk4";
    regression: "least_squares" (the default, relative ridge `ridge`) or "lwr" (locally
    weighted regression, eq. 2.14); overlap: kernel width as each kernel's activation at
    its neighbour's centre (default 0.5); rest_kernel: end the basis with a zero-weight
    kernel one spacing after tau, so that the DMP settles at its goal after the movement.

    scaling multiplies the forcing term by: None (the default, also "auto") g - y0 per
    DOF, and the amplitude for a DOF that ends where it starts (`dof_scaling` says which);
    "goal_offset" g - y0 for every DOF (eq. 2.3; the movement stretches with a new goal,
    cannot learn a DOF that ends where it starts);
    "normalized" (g - y0) / (|g_fit - y0_fit| + 1e-4) (eq. 2.18; learns such a DOF, but a
    new goal far from a start it nearly returned to magnifies it); "amplitude" A = max y -
    min y of the demonstration (eq. 2.19; independent of the goal, learns closed loops;
    the `amplitude` property scales them).

    final_velocity=True: imitate() keeps the demonstrations' final velocity (their mean,
    docs/MODEL.md §12) in the model: goal_yd is it, goal_y the goal reached at tau, and
    open_loop() and step() pass that goal with it (configure(goal_yd=...) overrides it;
    zeros end at rest). to_json() writes it (the `goal_velocity` field, as `dmp learn
    --final-velocity`), from_json() and pickle read it back. Off by default: the
    default learning is unchanged.

    canonical, local_frame: the model kind, as `dmp learn --canonical ... --local-frame`.
    canonical="exponential" (the default, eq. 2.2) or "second_order" (eqs. 2.16-2.17:
    the forcing term is gated by the velocity v, so it is 0 at the start; its gain
    alpha_v, beta_v = alpha_v / 4, defaults to alpha_z, and alpha_x does not apply).
    local_frame=True (exponential only): learned in a start-to-goal frame (paper section
    3.4, 2 or 3 DOFs, amplitude scaling): a new start_y/goal_y replays the movement
    rotated onto their direction and scaled by |g - y0| / L; open_loop() only (step(),
    obstacles, limits and goal_yd are a ValueError naming the kind). The combinations the
    command line tool refuses are a ValueError: second_order with local_frame or
    alpha_x, alpha_v without second_order, local_frame with a scaling other than
    "amplitude", final_velocity with either. Sequence and the optimizers take the
    exponential kind in world coordinates and name any other.
    """

    def __new__(
        cls,
        n_dims: int,
        n_basis: int = 20,
        dt: float = 0.001,
        alpha_z: float = 25.0,
        integrator: Literal["exponential", "euler", "rk4"] = "exponential",
        regression: Literal["least_squares", "lwr"] = "least_squares",
        *,
        beta_z: Optional[float] = None,
        alpha_x: Optional[float] = None,
        alpha_v: Optional[float] = None,
        ridge: float = 1e-9,
        overlap: Optional[float] = None,
        rest_kernel: bool = True,
        scaling: Optional[_ScalingOption] = None,
        final_velocity: bool = False,
        canonical: Literal["exponential", "second_order"] = "exponential",
        local_frame: bool = False,
    ) -> "DiscreteDMP": ...
    @overload
    def imitate(self, T: _ArrayLike, Y: _ArrayLike, trim: bool = False) -> None:
        """Learn from T (P,) and Y (P, n_dims), or from a list of (T, Y) demonstrations.

        trim=True detects onset and end at 2 % of peak speed (tau = 1.05 x the trimmed
        duration). Resets the configuration and the running state.
        """
    @overload
    def imitate(self, T: _Sequence[_Demo], Y: None = None, trim: bool = False) -> None: ...
    def configure(
        self,
        *,
        start_y: Optional[_ArrayLike] = None,
        goal_y: Optional[_ArrayLike] = None,
        tau: Optional[float] = None,
        amplitude: Optional[_ArrayLike] = None,
        goal_filter: _Gain = None,
        start_yd: Optional[_ArrayLike] = None,
        goal_yd: Optional[_ArrayLike] = None,
        max_velocity: Optional[_ArrayLike] = None,
        max_acceleration: Optional[_ArrayLike] = None,
    ) -> None:
        """Set start y0, goal g (one value per DOF) and tau (duration, s).

        start_yd: the start velocity per DOF (a robot already moving); None = the
        learned one (the demonstration's, scaled with the movement); not given =
        unchanged. Like start_y it moves the running state while t == 0.

        Goal and tau act on the running movement from the next step on; a new start also
        moves the position while t == 0 (otherwise call reset()). amplitude: A per DOF
        (for the DOFs scaled by their amplitude; ValueError when no DOF is).

        goal_filter: gain alpha_g of tau dg/dt = alpha_g (g0 - g) (eq. 2.15); True = the
        paper's alpha_z / 2; None, False or 0 = off; not given = unchanged. When on, a
        goal set while step() runs (t > 0) is the target g0 and the goal of the dynamics
        (current_goal_y) follows it smoothly, so ydd does not jump. Acts on step() only
        (open_loop() starts from rest with the configured goal). Switching it off sets
        the configured goal at once.

        goal_yd: the final velocity per DOF with which open_loop() passes the goal at
        t = tau (moving goal, eq. 12.1, docs/MODEL.md §12; afterwards it keeps moving
        with goal_yd); None or zeros = the ordinary DMP (bit for bit); not given =
        unchanged. step() honours it too (equal to open_loop() to 1e-12); a goal_yd
        changed while step() runs takes effect from the next step with position and
        velocity continuous. open_loop() and step() refuse goal_yd with obstacles or
        limits (step(): also with coupling inputs, holding or a measured y/yd).
        imitate() resets it.

        max_velocity, max_acceleration: per-DOF limits of step() and open_loop() (either
        or both; None = off; not given = unchanged; open_loop()'s own arguments take
        precedence). reset() plans the whole movement at the model's dt (docs/MODEL.md
        §11) and step() runs the limited movement, equal to open_loop() sample for sample
        at that dt. They take effect at reset() (step() resets a movement that has not
        started, and refuses one that runs). step() under limits takes no coupling
        inputs, obstacles, holding or measured y/yd. imitate() resets them.
        """
    def reset(self) -> None:
        """Back to rest at start_y, phase x = 1, t = 0."""
    def step(
        self,
        coupling_t: Optional[_ArrayLike] = None,
        coupling_c: float = 0.0,
        dt: Optional[float] = None,
        *,
        obstacles: Optional["Obstacles"] = None,
        holding: Optional["Holding"] = None,
        y_actual: Optional[_ArrayLike] = None,
        y: Optional[_ArrayLike] = None,
        yd: Optional[_ArrayLike] = None,
    ) -> Tuple[_FloatArray, _FloatArray, _FloatArray]:
        """One integration step; returns (y, yd, ydd) after the step (ydd with this step's
        coupling terms).

        y, yd: the measured position and/or velocity (n_dims,) to step from (closed loop;
        either may be left out); equal to the internal step when they are the DMP's own.

        obstacles: an Obstacles whose avoidance term (eqs. 3.2-3.4) is added to C_t for
        this step; the DMP must have 2 or 3 DOFs, as many as obstacles.n_dims (else
        ValueError). holding, y_actual: a Holding and the measured position (n_dims,),
        both or neither: its feedback (eqs. 3.9-3.11) is added to C_t and slows the step."""
    @overload
    def open_loop(
        self,
        dt: Optional[float] = None,
        duration: Optional[float] = None,
        derivatives: Literal[False] = False,
        *,
        obstacles: Optional["Obstacles"] = None,
        max_velocity: Optional[_ArrayLike] = None,
        max_acceleration: Optional[_ArrayLike] = None,
    ) -> Tuple[_FloatArray, _FloatArray]:
        """T (P,), Y (P, n_dims); derivatives=True adds YD, YDD. Duration defaults to tau;
        does not touch the running state. obstacles: run the rollout with their
        avoidance term (eqs. 3.2-3.4), equal to step(obstacles=...) at every sample; the
        DMP must have 2 or 3 DOFs, as many as obstacles.n_dims (else ValueError).
        max_velocity, max_acceleration: per-DOF limits; the phase slows (temporal
        coupling, eq. 3.11) so that |YD| and |YDD| stay within them on the unlimited
        path, only later (T then runs past duration, which counts nominal time)."""
    @overload
    def open_loop(
        self,
        dt: Optional[float] = None,
        duration: Optional[float] = None,
        *,
        derivatives: Literal[True],
        obstacles: Optional["Obstacles"] = None,
        max_velocity: Optional[_ArrayLike] = None,
        max_acceleration: Optional[_ArrayLike] = None,
    ) -> Tuple[_FloatArray, _FloatArray, _FloatArray, _FloatArray]: ...
    @property
    def weights(self) -> _FloatArray:
        """(n_dims, n_basis) copy of the weights; assign an array of that shape to change."""
    @weights.setter
    def weights(self, value: _ArrayLike) -> None: ...
    @property
    def tau(self) -> float: ...
    @tau.setter
    def tau(self, value: float) -> None: ...
    @property
    def goal_y(self) -> _FloatArray: ...
    @goal_y.setter
    def goal_y(self, value: _ArrayLike) -> None: ...
    @property
    def start_y(self) -> _FloatArray: ...
    @start_y.setter
    def start_y(self, value: _ArrayLike) -> None: ...
    @property
    def scaling(self) -> _ScalingOption:
        """Forcing-term scaling option chosen in the constructor (read-only)."""
    @property
    def dof_scaling(self) -> list[_Scaling]:
        """The learned model's scaling of each DOF (with "auto": "amplitude" for a DOF
        that ends where it starts, "goal_offset" for the others)."""
    @property
    def amplitude(self) -> Optional[_FloatArray]:
        """A per DOF when some DOF is scaled by it (settable; the DOFs scaled by g - y0
        ignore their entry); None when no DOF is."""
    @amplitude.setter
    def amplitude(self, value: _ArrayLike) -> None: ...
    @property
    def goal_filter(self) -> Optional[float]:
        """Goal filter gain alpha_g (eq. 2.15) or None (off); set like configure()."""
    @goal_filter.setter
    def goal_filter(self, value: _Gain) -> None: ...
    @property
    def current_goal_y(self) -> _FloatArray:
        """Goal of the running state (follows goal_y through the goal filter)."""
    @property
    def current_y(self) -> _FloatArray:
        """Position of the running state; settable (a measured position)."""
    @current_y.setter
    def current_y(self, value: _ArrayLike) -> None: ...
    @property
    def current_yd(self) -> _FloatArray:
        """Velocity of the running state; settable (a measured velocity)."""
    @current_yd.setter
    def current_yd(self, value: _ArrayLike) -> None: ...
    @property
    def t(self) -> float: ...
    @t.setter
    def t(self, value: float) -> None: ...
    @property
    def phase(self) -> float: ...
    @phase.setter
    def phase(self, value: float) -> None: ...
    @property
    def n_dims(self) -> int: ...
    @property
    def n_basis(self) -> int: ...
    @property
    def dt(self) -> float: ...
    @property
    def integrator(self) -> str: ...
    @integrator.setter
    def integrator(self, value: Literal["exponential", "euler", "rk4"]) -> None: ...
    @property
    def fit_report(self) -> Optional[dict]:
        """Reproduction errors against the (first) demonstration given to imitate(): per
        DOF RMSE / range of position, velocity and acceleration ("position", "velocity",
        "acceleration" lists), "samples", "gaps" (start, end) of the time stamps, "hints"
        and "warning" (a sentence when the position error exceeds 2 % of a range, else
        None), "scaling" (each DOF's forcing-term scaling, as dof_scaling). Computed when
        read; None for a model loaded with from_json."""
    @property
    def start_yd(self) -> _FloatArray:
        """The start velocity reset() and open_loop() use (configured or learned)."""
    @property
    def goal_yd(self) -> _FloatArray:
        """The final velocity of open_loop() and step() (eq. 12.1, docs/MODEL.md §12):
        configured, or the one the model keeps (final_velocity=True or a file with it);
        zeros = the ordinary DMP."""
    @property
    def imitated(self) -> bool: ...
    @property
    def kind(self) -> Literal["discrete", "discrete_second_order", "discrete_local_frame"]:
        """The model kind (its model-file name)."""
    @property
    def canonical(self) -> Literal["exponential", "second_order"]: ...
    @property
    def local_frame(self) -> bool: ...
    def to_json(self) -> str:
        """The learned model as a dmpkit model file (JSON): weights, scaling, learned
        start, goal, tau (and amplitude); not configure()'d values nor the filter (pickle
        keeps those)."""
    @staticmethod
    def from_json(s: str) -> "DiscreteDMP":
        """Load a model file written by to_json() or the `dmp` tool."""
    def __reduce__(self) -> Tuple[Any, ...]: ...
    def __setstate__(self, state: dict) -> None: ...

@final
class RhythmicDMP:
    """Rhythmic (limit-cycle) DMP, eqs. 2.1, 2.5-2.7; tau = period / 2 pi.

    imitate() finds the period by Fourier analysis and sets the anchor goal_y =
    (min + max) / 2 per DOF and amplitude 1.

    oscillator, fourier: the model kind, as `dmp learn --kind rhythmic --canonical
    phase|hopf --fourier`. oscillator="phase" (the default, eq. 2.5) or "hopf" (a Hopf
    oscillator: started from rest the rhythm grows smoothly onto its limit cycle).
    fourier=True (phase only): the forcing term takes the 2-D Fourier input (eqs.
    2.21-2.22), a cosine and a sine weight per kernel, so `weights` has 2 * n_basis
    columns. hopf with fourier is a ValueError, as in the command line tool.
    """

    def __new__(
        cls,
        n_dims: int,
        n_basis: int = 20,
        dt: float = 0.001,
        alpha_z: float = 25.0,
        integrator: Literal["exponential", "euler", "rk4"] = "exponential",
        regression: Literal["least_squares", "lwr"] = "least_squares",
        *,
        beta_z: Optional[float] = None,
        ridge: float = 1e-9,
        overlap: Optional[float] = None,
        oscillator: Literal["phase", "hopf"] = "phase",
        fourier: bool = False,
    ) -> "RhythmicDMP": ...
    @overload
    def imitate(self, T: _ArrayLike, Y: _ArrayLike) -> None:
        """Learn from a periodic T (P,), Y (P, n_dims) holding at least one period."""
    @overload
    def imitate(self, T: _Sequence[_Demo], Y: None = None) -> None: ...
    def configure(
        self,
        *,
        start_y: Optional[_ArrayLike] = None,
        goal_y: Optional[_ArrayLike] = None,
        tau: Optional[float] = None,
        amplitude: Optional[_ArrayLike] = None,
        period: Optional[float] = None,
        goal_filter: _Gain = None,
        amplitude_filter: _Gain = None,
        start_yd: Optional[_ArrayLike] = None,
        max_velocity: Optional[_ArrayLike] = None,
        max_acceleration: Optional[_ArrayLike] = None,
    ) -> None:
        """Set start position, anchor, amplitude r per DOF, and tau or period (2 pi tau).

        amplitude_filter: gain alpha_r of tau dr/dt = alpha_r (r0 - r) (eq. 2.20);
        goal_filter: the same filter on the anchor (eq. 2.15). True = alpha_z / 2; None,
        False or 0 = off; not given = unchanged. When on, an amplitude (anchor) set while
        step() runs (t > 0) is the target and current_amplitude (current_goal_y) follows
        it smoothly. They act on step() only. start_yd: as DiscreteDMP.configure (the
        default starts on the learned cycle, at the demonstration's first velocity).
        max_velocity, max_acceleration: as DiscreteDMP.configure (the plan covers
        open_loop()'s default duration, two periods; later steps keep its last ratio).
        """
    def reset(self) -> None: ...
    def step(
        self,
        coupling_t: Optional[_ArrayLike] = None,
        coupling_c: float = 0.0,
        dt: Optional[float] = None,
        *,
        holding: Optional["Holding"] = None,
        y_actual: Optional[_ArrayLike] = None,
        frequency: Optional["AdaptiveFrequency"] = None,
        y: Optional[_ArrayLike] = None,
        yd: Optional[_ArrayLike] = None,
    ) -> Tuple[_FloatArray, _FloatArray, _FloatArray]:
        """One integration step, as DiscreteDMP.step (no obstacles: obstacle avoidance is
        DiscreteDMP's only). frequency: an AdaptiveFrequency that locks frequency and phase
        to the external rhythm given to it (eq. 3.7)."""
    @overload
    def open_loop(
        self,
        dt: Optional[float] = None,
        duration: Optional[float] = None,
        derivatives: Literal[False] = False,
        *,
        max_velocity: Optional[_ArrayLike] = None,
        max_acceleration: Optional[_ArrayLike] = None,
    ) -> Tuple[_FloatArray, _FloatArray]:
        """T (P,), Y (P, n_dims); derivatives=True adds YD, YDD. Duration defaults to tau
        (discrete) or two periods (rhythmic); does not touch the running state.
        max_velocity, max_acceleration: per-DOF limits, as DiscreteDMP.open_loop."""
    @overload
    def open_loop(
        self,
        dt: Optional[float] = None,
        duration: Optional[float] = None,
        *,
        derivatives: Literal[True],
        max_velocity: Optional[_ArrayLike] = None,
        max_acceleration: Optional[_ArrayLike] = None,
    ) -> Tuple[_FloatArray, _FloatArray, _FloatArray, _FloatArray]: ...
    @property
    def weights(self) -> _FloatArray: ...
    @weights.setter
    def weights(self, value: _ArrayLike) -> None: ...
    @property
    def tau(self) -> float: ...
    @tau.setter
    def tau(self, value: float) -> None: ...
    @property
    def period(self) -> float: ...
    @period.setter
    def period(self, value: float) -> None: ...
    @property
    def goal_y(self) -> _FloatArray: ...
    @goal_y.setter
    def goal_y(self, value: _ArrayLike) -> None: ...
    @property
    def start_y(self) -> _FloatArray: ...
    @start_y.setter
    def start_y(self, value: _ArrayLike) -> None: ...
    @property
    def amplitude(self) -> _FloatArray: ...
    @amplitude.setter
    def amplitude(self, value: _ArrayLike) -> None: ...
    @property
    def goal_filter(self) -> Optional[float]:
        """Anchor filter gain (eq. 2.15) or None (off); set like configure()."""
    @goal_filter.setter
    def goal_filter(self, value: _Gain) -> None: ...
    @property
    def amplitude_filter(self) -> Optional[float]:
        """Amplitude filter gain alpha_r (eq. 2.20) or None (off); set like configure()."""
    @amplitude_filter.setter
    def amplitude_filter(self, value: _Gain) -> None: ...
    @property
    def current_goal_y(self) -> _FloatArray:
        """Anchor of the running state (follows goal_y through the goal filter)."""
    @property
    def current_amplitude(self) -> _FloatArray:
        """Amplitude of the running state (follows amplitude through the filter)."""
    @property
    def current_y(self) -> _FloatArray:
        """Position of the running state; settable (a measured position)."""
    @current_y.setter
    def current_y(self, value: _ArrayLike) -> None: ...
    @property
    def current_yd(self) -> _FloatArray:
        """Velocity of the running state; settable (a measured velocity)."""
    @current_yd.setter
    def current_yd(self, value: _ArrayLike) -> None: ...
    @property
    def t(self) -> float: ...
    @t.setter
    def t(self, value: float) -> None: ...
    @property
    def phase(self) -> float: ...
    @phase.setter
    def phase(self, value: float) -> None: ...
    @property
    def n_dims(self) -> int: ...
    @property
    def n_basis(self) -> int: ...
    @property
    def dt(self) -> float: ...
    @property
    def integrator(self) -> str: ...
    @integrator.setter
    def integrator(self, value: Literal["exponential", "euler", "rk4"]) -> None: ...
    @property
    def fit_report(self) -> Optional[dict]:
        """As DiscreteDMP.fit_report."""
    @property
    def start_yd(self) -> _FloatArray:
        """The start velocity reset() and open_loop() use (configured or learned)."""
    @property
    def imitated(self) -> bool: ...
    @property
    def kind(self) -> Literal["rhythmic", "rhythmic_hopf", "rhythmic_fourier"]:
        """The model kind (its model-file name)."""
    @property
    def oscillator(self) -> Literal["phase", "hopf"]: ...
    @property
    def fourier(self) -> bool: ...
    def to_json(self) -> str: ...
    @staticmethod
    def from_json(s: str) -> "RhythmicDMP": ...
    def __reduce__(self) -> Tuple[Any, ...]: ...
    def __setstate__(self, state: dict) -> None: ...

def from_json(s: str) -> Union[DiscreteDMP, RhythmicDMP, "CartesianDMP"]:
    """Load a dmpkit model file as the class of its kind: DiscreteDMP (discrete,
    discrete_second_order, discrete_local_frame), RhythmicDMP (rhythmic, rhythmic_hopf,
    rhythmic_fourier) or CartesianDMP (cartesian, cartesian_rhythmic)."""

@final
class Obstacles:
    """Point or spherical obstacles for DiscreteDMP.open_loop/step(obstacles=...)
    (paper eqs. 3.2-3.4; spheres are dmpkit's extension). RhythmicDMP has no obstacle
    avoidance.

    centers: (K, 2) or (K, 3), one obstacle per row ((2,) or (3,) for one); the DMP must
    have that many DOFs. radii: (K,) or a scalar for all; None or 0 = points (the paper's
    formula); a sphere measures the angle to its tangent cone. gamma: gain (paper 1000,
    >= 0); beta: angular decay (paper 20/pi, > 0). C_t = gamma R yd theta exp(-beta theta)
    turns the velocity away from each obstacle; it depends on the angle theta between the
    velocity and the obstacle only, not on the distance. Immutable; picklable.
    """

    def __new__(
        cls,
        centers: _ArrayLike,
        radii: Optional[_ArrayLike] = None,
        gamma: float = 1000.0,
        beta: float = 6.366197723675814,
    ) -> "Obstacles": ...
    @property
    def centers(self) -> _FloatArray:
        """(K, n_dims) copy of the centres."""
    @property
    def radii(self) -> _FloatArray:
        """(K,) radii (0 = a point)."""
    @property
    def gamma(self) -> float: ...
    @property
    def beta(self) -> float: ...
    @property
    def n_dims(self) -> int:
        """2 or 3: the DOF count of the DMPs they apply to."""
    def __len__(self) -> int: ...
    def __reduce__(self) -> Tuple[Any, ...]: ...

@final
class Holding:
    """Disturbance rejection while the robot is held (paper eqs. 3.8-3.11), for
    DiscreteDMP.step / RhythmicDMP.step(holding=h, y_actual=y_measured).

    The filtered tracking error e' = alpha_e (y_actual - y - e) feeds back as C_t = k_t e
    and slows the DMP, tau -> tau (1 + k_c |e|^2): while the robot is held the movement
    waits, and it resumes when released. Defaults are the paper's gains. Mutable (keeps e
    between steps); picklable (with e).
    """

    def __new__(
        cls,
        n_dims: int,
        alpha_e: float = 5.0,
        k_t: float = 1000.0,
        k_c: float = 10000.0,
    ) -> "Holding": ...
    @property
    def error(self) -> _FloatArray:
        """(n_dims,) copy of the filtered error e."""
    @property
    def tau_factor(self) -> float:
        """1 + k_c |e|^2: how much the next step slows the DMP."""
    @property
    def alpha_e(self) -> float: ...
    @property
    def k_t(self) -> float: ...
    @property
    def k_c(self) -> float: ...
    @property
    def n_dims(self) -> int: ...
    def reset(self) -> None:
        """e = 0 (a new movement)."""
    def __reduce__(self) -> Tuple[Any, ...]: ...
    def __setstate__(self, state: Any) -> None: ...

@final
class Sequence:
    """Discrete primitives run one after another without stopping (docs/MODEL.md §13).

    Segment i starts from the position and velocity segment i - 1 reached and passes its
    goal at t = its tau with a via velocity (the moving goal of eq. 12.1; the chord from
    the previous goal to the next over the two segments' durations); the last runs
    1.5 tau and ends at rest at its goal. dmps: learned DiscreteDMP objects with the same
    n_dims; each segment copies its learned model with its configured goal_y and tau; the
    sequence starts at rest at the first one's configured start_y (other start_y, and
    amplitude, start_yd and goal_yd, do not apply). goals: None or one entry per segment,
    each None (the configured goal) or one value per DOF. open_loop() runs the whole
    sequence; reset() and step() run it one step at a time (equal to open_loop() to
    1e-12). Not picklable.
    """

    def __new__(
        cls,
        dmps: _Sequence[DiscreteDMP],
        goals: Optional[_Sequence[Optional[_ArrayLike]]] = None,
    ) -> "Sequence": ...
    @overload
    def open_loop(
        self,
        dt: Optional[float] = None,
        derivatives: Literal[False] = False,
        *,
        stops: bool = False,
    ) -> Tuple[_FloatArray, _FloatArray]:
        """T (P,), Y (P, n_dims); derivatives=True adds YD, YDD. dt defaults to the first
        DiscreteDMP's; segment i runs round(tau / dt) steps, so each junction is a
        sample. stops=True: each primitive runs 1.5 tau from rest instead (comparison)."""
    @overload
    def open_loop(
        self,
        dt: Optional[float] = None,
        *,
        derivatives: Literal[True],
        stops: bool = False,
    ) -> Tuple[_FloatArray, _FloatArray, _FloatArray, _FloatArray]: ...
    def reset(self, dt: Optional[float] = None, *, stops: bool = False) -> None:
        """Put step()'s state at the start (as open_loop() with the same dt and stops):
        segment 0, at rest at start_y, t = 0."""
    def step(self) -> Tuple[_FloatArray, _FloatArray, _FloatArray]:
        """One step of reset()'s dt (reset() first if never called): y, yd, ydd
        (n_dims,) after it. A segment that has run its steps hands its position and
        velocity over to the next, as open_loop() does; after the last segment's steps
        (finished) the last primitive keeps running at its goal."""
    @property
    def t(self) -> float:
        """Time of step()'s state since the start, s."""
    @property
    def segment(self) -> int:
        """Index of the segment step() runs."""
    @property
    def finished(self) -> bool:
        """Whether step() has run as many steps as open_loop() has samples after the
        first."""
    @property
    def n_segments(self) -> int: ...
    @property
    def n_dims(self) -> int: ...
    @property
    def start_y(self) -> _FloatArray:
        """(n_dims,): the first DiscreteDMP's configured start_y."""
    @property
    def goals(self) -> _FloatArray:
        """(n_segments, n_dims): each segment's goal."""
    @property
    def via_velocities(self) -> _FloatArray:
        """(n_segments, n_dims): the velocity each segment passes its goal with (zeros for
        the last)."""
    def __len__(self) -> int: ...

@final
class AdaptiveFrequency:
    """Adaptive frequency and phase locking of a RhythmicDMP (paper eq. 3.7, Figure 10),
    for RhythmicDMP.step(frequency=lock).

    tau phi' = omega, tau omega' = k_omega (omega_ext - omega) + k_phi wrap(phi_ext - phi
    + phase_offset); omega is the frequency relative to the learned one (1 replays it, 0 is
    rest, the default start). Give the external rhythm before each step with
    set_external(phase, angular_frequency) (e.g. from BeatTracker.estimate). The waveform
    is kept at any frequency. k_phi=None: equal to k_omega. Mutable; picklable.
    """

    def __new__(
        cls,
        k_omega: float = 10.0,
        k_phi: Optional[float] = None,
        phase_offset: float = 0.0,
        omega: float = 0.0,
    ) -> "AdaptiveFrequency": ...
    def set_external(self, phase: float, angular_frequency: float) -> None:
        """The external rhythm now: phase (rad, any range), angular frequency (rad/s, >= 0)."""
    def clear_external(self) -> None:
        """No external rhythm: omega stays where it is."""
    @property
    def omega(self) -> float:
        """Relative frequency (1 = learned, 0 = rest)."""
    @omega.setter
    def omega(self, value: float) -> None: ...
    @property
    def k_omega(self) -> float: ...
    @property
    def k_phi(self) -> float: ...
    @property
    def phase_offset(self) -> float:
        """Desired phase offset to the external rhythm, rad."""
    @phase_offset.setter
    def phase_offset(self, value: float) -> None: ...
    def __reduce__(self) -> Tuple[Any, ...]: ...
    def __setstate__(self, state: Any) -> None: ...

@final
class BeatTracker:
    """Phase and angular frequency of an external rhythm known only from its beat events
    (beat k is phase 2 pi k). The next interval is predicted from the last two (a linear
    trend), the phase extrapolated between beats. Not picklable."""

    def __new__(cls) -> "BeatTracker": ...
    def beat(self, t: float) -> None:
        """A beat heard at time t, s."""
    def estimate(self, t: float) -> Optional[Tuple[float, float]]:
        """(phase in [0, 2 pi), angular frequency in rad/s) at time t; None before two beats."""
    @property
    def predicted_period(self) -> Optional[float]:
        """Predicted length of the current inter-beat interval, s."""

@final
class CartesianDMP:
    """Cartesian pose DMP (docs/MODEL.md §14): a position and a unit quaternion on one
    phase; discrete (point to point) or rhythmic=True (limit cycle around an anchor pose).
    The orientation's state is the logarithmic error 2 log(g^-1 q) to the goal, so the
    output is unit by construction and converges to the goal orientation. One class for
    both kinds: from_json loads either kind of pose model file.

    A pose is the 7-vector x, y, z, qw, qx, qy, qz (scalar-first quaternion, either sign,
    normalised), as in movement_primitives. Picklable (model, configuration and running
    state, bit for bit).
    """

    def __new__(
        cls,
        n_basis: int = 20,
        dt: float = 0.001,
        *,
        rhythmic: bool = False,
        alpha_z: float = 25.0,
        regression: Literal["least_squares", "lwr"] = "least_squares",
        scaling: Optional[Literal["goal_offset", "amplitude"]] = None,
    ) -> "CartesianDMP": ...
    def imitate(
        self,
        T: _ArrayLike,
        Y: Optional[_ArrayLike] = None,
        Q: Optional[_ArrayLike] = None,
        *,
        P: Optional[_ArrayLike] = None,
    ) -> None:
        """Learn from T (P,) and poses Y (P, 7) x, y, z, qw, qx, qy, qz; or
        imitate(T, P, Q) with positions P (P, 3) and quaternions Q (P, 4) w, x, y, z.
        Quaternions of any norm > 0 and either sign."""
    def configure(
        self,
        *,
        start_y: Optional[_ArrayLike] = None,
        goal_y: Optional[_ArrayLike] = None,
        tau: Optional[float] = None,
        start_position: Optional[_ArrayLike] = None,
        start_orientation: Optional[_ArrayLike] = None,
        goal_position: Optional[_ArrayLike] = None,
        goal_orientation: Optional[_ArrayLike] = None,
    ) -> None:
        """New start / goal (rhythmic: anchor) poses (7,) or their parts (position (3,),
        quaternion (4,); a pose with its parts is a ValueError) and tau; resets the
        state."""
    def reset(self) -> None: ...
    def step(
        self,
        position: Optional[_ArrayLike] = None,
        velocity: Optional[_ArrayLike] = None,
        orientation: Optional[_ArrayLike] = None,
        angular_velocity: Optional[_ArrayLike] = None,
        dt: Optional[float] = None,
        *,
        y: Optional[_ArrayLike] = None,
    ) -> Tuple[_FloatArray, _FloatArray, _FloatArray]:
        """One step; measured values given replace the state's (closed loop): the pose y
        (7,) or its parts position (3,), orientation (4,); velocity (3,), angular_velocity
        (3,) rad/s in the fixed frame. Returns (y (7,) x, y, z, qw, qx, qy, qz, velocity
        (3,), angular_velocity (3,))."""
    @overload
    def open_loop(
        self,
        dt: Optional[float] = None,
        duration: Optional[float] = None,
        derivatives: Literal[False] = False,
        *,
        max_velocity: Optional[_ArrayLike] = None,
        max_acceleration: Optional[_ArrayLike] = None,
    ) -> Tuple[_FloatArray, _FloatArray]:
        """(T (P,), Y (P, 7) x, y, z, qw, qx, qy, qz). max_velocity, max_acceleration: 6
        values each (x, y, z, then wx, wy, wz): the phase slows so that none is exceeded,
        on the same path (docs/MODEL.md §11)."""
    @overload
    def open_loop(
        self,
        dt: Optional[float] = None,
        duration: Optional[float] = None,
        derivatives: Literal[True] = ...,
        *,
        max_velocity: Optional[_ArrayLike] = None,
        max_acceleration: Optional[_ArrayLike] = None,
    ) -> Tuple[_FloatArray, _FloatArray, _FloatArray, _FloatArray, _FloatArray, _FloatArray]:
        """(T, Y, linear velocities, linear accelerations, angular velocities (rad/s),
        angular accelerations (rad/s^2)), the last four (P, 3) in the fixed frame."""
    def to_json(self) -> str: ...
    @staticmethod
    def from_json(s: str) -> "CartesianDMP": ...
    def __reduce__(self) -> Tuple[Any, ...]: ...
    def __setstate__(self, state: Any) -> None: ...
    @property
    def rhythmic(self) -> bool: ...
    @property
    def n_basis(self) -> int: ...
    @property
    def dt(self) -> float: ...
    @property
    def tau(self) -> float: ...
    @property
    def start(self) -> Tuple[_FloatArray, _FloatArray]:
        """(position (3,), quaternion (4,))."""
    @property
    def goal(self) -> Tuple[_FloatArray, _FloatArray]:
        """(position (3,), quaternion (4,)); the anchor of a rhythmic DMP."""
    @property
    def start_y(self) -> _FloatArray:
        """The start pose (7,) x, y, z, qw, qx, qy, qz."""
    @property
    def goal_y(self) -> _FloatArray:
        """The goal (rhythmic: anchor) pose (7,) x, y, z, qw, qx, qy, qz."""
    @property
    def t(self) -> float: ...

# ---------------------------------------------------------------------------------------
# Rotation conversions (scalar-first quaternions w, x, y, z), row by row over any leading
# dimensions: (3, 3) -> (4,), (n, 3, 3) -> (n, 4), ...
#
# Hemisphere: q and -q are the same rotation. From matrices: w >= 0. From rotation
# vectors: exp(V/2) (w < 0 past half a turn; continuous along a path). To rotation
# vectors and axis-angle: the angle in [0, pi], the same for q and -q.

def quaternions_from_matrices(R: _ArrayLike) -> _FloatArray:
    """Unit quaternions (..., 4), w >= 0, of rotation matrices R (..., 3, 3); each must be
    a rotation to 1e-6 (every entry of R^T R - I and det R - 1), else ValueError."""

def matrices_from_quaternions(Q: _ArrayLike) -> _FloatArray:
    """Rotation matrices (..., 3, 3) of quaternions Q (..., 4) (normalised, norm >= 1e-6)."""

def quaternions_from_rotation_vectors(V: _ArrayLike) -> _FloatArray:
    """Unit quaternions (..., 4) exp(V/2) of rotation vectors V (..., 3) (axis * angle)."""

def rotation_vectors_from_quaternions(Q: _ArrayLike) -> _FloatArray:
    """Rotation vectors (..., 3), angle in [0, pi], of quaternions Q (..., 4)."""

def quaternions_from_axis_angle(axis: _ArrayLike, angle: _ArrayLike) -> _FloatArray:
    """Unit quaternions (..., 4) of rotations by angle (scalar or (...)) about axis
    (..., 3) (normalised; norm >= 1e-6); one axis (3,) with angles (...) turns about it
    by each angle."""

def axis_angle_from_quaternions(Q: _ArrayLike) -> Tuple[_FloatArray, _FloatArray]:
    """(unit axes (..., 3), angles (...) in [0, pi]) of quaternions Q (..., 4); no
    rotation has the axis (1, 0, 0)."""

# ---------------------------------------------------------------------------------------
# Movement recognition (paper section 3.3; the core's dmpkit::recognize)

_Feature = Literal["forcing", "weights", "gated"]

def features(
    demos: _Sequence[_Demo],
    n_basis: int = 20,
    feature: _Feature = "forcing",
    *,
    alpha_z: float = 25.0,
) -> _FloatArray:
    """Feature vectors (M, F) of M demonstrations, one row each, in the order given.

    Each (T, Y) pair (T of shape (P,), Y of shape (P, D) or (P,) for one DOF, the same D
    for all) is fitted by a discrete DMP with n_basis kernels per DOF (default gains from
    alpha_z, dt = 0.001; a DOF that ends where it starts is scaled by its amplitude,
    eq. 2.19). feature: "forcing" (default) the forcing term at the kernel centres but the
    last, divided per DOF by the DOF's position range, F = D (n_basis - 1): invariant to
    scaling each axis and to the speed of the movement; "weights" the paper's raw
    weights, F = D n_basis; "gated" the weights times the phase at their centre,
    F = D n_basis. Rows are DOF-major (DOF 1's values, then DOF 2's, ...).
    """

def correlation(a: _ArrayLike, b: _ArrayLike) -> float:
    """The paper's similarity a.b / (|a| |b|) of two feature vectors of shape (F,); 0 if
    either is zero."""

def similarity(F: _ArrayLike) -> _FloatArray:
    """The correlation of every pair of rows of F (M, F): an (M, M) symmetric matrix with
    1 on the diagonal (0 for a zero row), as in the paper's Figure 13."""

def dtw(Y1: _ArrayLike, Y2: _ArrayLike, band: Optional[int] = None) -> float:
    """Dynamic time warping distance of two position sequences (P1, D) and (P2, D) (or
    (P,)): Euclidean local cost, steps (1,0), (0,1), (1,1), the accumulated cost (not
    divided by the path length). band: Sakoe-Chiba half-width in samples (widened to
    |P1 - P2|), None = no band. O(P1 P2): subsample long recordings (Y[::10])."""

def dtw_matrix(
    sequences: _Sequence[_ArrayLike], band: Optional[int] = None
) -> npt.NDArray[np.float64]:
    """Pairwise DTW distances (as dtw) of position sequences, each (P, D) or (P,), the
    same D for all: (M, M), symmetric, zero diagonal, on all cores without the GIL.
    band: Sakoe-Chiba half-width in samples for every pair, None = no band. For
    leave_one_out(D, labels, higher_is_better=False)."""

def leave_one_out(
    S: _ArrayLike,
    labels: _Sequence[Any],
    *,
    higher_is_better: bool = True,
) -> Tuple[float, List[Any], npt.NDArray[np.int64]]:
    """Leave-one-out 1-nearest-neighbour classification on a square score matrix S (M, M).

    Each instance gets the label of the other instance with the highest score
    (correlations, e.g. similarity(features(demos))) or, with higher_is_better=False, the
    lowest (distances, e.g. DTW); ties go to the lower index. labels: one hashable label
    per instance (M >= 2). Returns (accuracy, predicted labels, nearest-neighbour index of
    each instance).
    """

# ---------------------------------------------------------------------------------------
# Policy improvement (paper section 4; the crate dmpkit-opt): PI^BB and CMA-ES

_Method = Literal["pibb", "cmaes"]
_Param = Literal["weights", "goal", "tau"]
_Params = Union[_Param, _Sequence[_Param]]
# None: scaled to the primitive; a number for every group; {"weights": .., "goal": ..,
# "tau": ..}; or one value per parameter (in the order of Optimizer.names)
_Sigma = Union[None, float, Dict[str, float], _ArrayLike]
_Covariance = Literal["adapt", "decay", "fixed"]

@final
class Optimizer:
    """Black-box policy improvement of a DiscreteDMP, ask/tell.

    method: "pibb" (Stulp & Sigaud 2013: weights exp(-h (J - J_min)/(J_max - J_min)),
    reward-weighted mean and covariance) or "cmaes" (Hansen's tutorial). params: which of
    "weights", "goal", "tau" are searched; dofs: the DOFs whose weights and goal are
    searched (None: all). sigma: exploration standard deviations, > 0, in each
    parameter's units (None: 0.25 max|w| for the weights, 0.1 |g - y0| for the goal,
    0.1 tau for tau). n_samples: candidates per update (>= 2). seed: the same seed gives
    bit-identical candidates and updates. PI^BB options: h (eliteness), covariance
    "adapt" (eigenvalues kept >= (floor sigma)^2), "decay" (times `decay` per update) or
    "fixed".
    """

    def __new__(
        cls,
        dmp: DiscreteDMP,
        method: _Method = "pibb",
        params: _Params = ("weights",),
        sigma: _Sigma = None,
        n_samples: int = 10,
        seed: int = 0,
        *,
        dofs: Optional[_Sequence[int]] = None,
        h: float = 10.0,
        covariance: _Covariance = "adapt",
        floor: float = 0.1,
        decay: float = 0.9,
    ) -> "Optimizer": ...
    def ask(self) -> List[DiscreteDMP]:
        """n_samples candidates: copies of the starting DMP (its options, start, start
        velocity and goal filter) with the candidate's weights, goal_y and tau. Asking
        again before tell() draws a new batch."""
    def tell(self, costs: _ArrayLike) -> None:
        """The costs (lower is better) of the last ask()'s candidates, in order; inf marks
        a failed candidate, NaN raises ValueError."""
    @property
    def best(self) -> Optional[DiscreteDMP]:
        """The lowest-cost candidate told so far (None before the first tell)."""
    @property
    def best_cost(self) -> Optional[float]: ...
    @property
    def history(self) -> _FloatArray:
        """The costs told, (updates, n_samples)."""
    @property
    def mean(self) -> DiscreteDMP:
        """The search distribution's mean as a DiscreteDMP."""
    @property
    def theta(self) -> _FloatArray:
        """The mean's parameters (n_params,), in the order of names."""
    @property
    def spread(self) -> _FloatArray:
        """Standard deviation of the search per parameter (n_params,), in its units."""
    @property
    def names(self) -> List[str]:
        """"weights[j][i]", "goal[j]", "tau", in the order of theta."""
    @property
    def n_params(self) -> int: ...
    @property
    def n_samples(self) -> int: ...
    @property
    def updates(self) -> int: ...
    @property
    def method(self) -> _Method: ...

def optimize(
    dmp: DiscreteDMP,
    cost: Optional[Callable[[DiscreteDMP], float]] = None,
    n_updates: int = 40,
    n_samples: int = 10,
    method: _Method = "pibb",
    seed: int = 0,
    *,
    params: _Params = ("weights",),
    sigma: _Sigma = None,
    dofs: Optional[_Sequence[int]] = None,
    batch_cost: Optional[
        Callable[[_FloatArray, _FloatArray, _FloatArray, _FloatArray], _ArrayLike]
    ] = None,
    duration: Optional[float] = None,
    h: float = 10.0,
    covariance: _Covariance = "adapt",
    floor: float = 0.1,
    decay: float = 0.9,
) -> Tuple[DiscreteDMP, _FloatArray]:
    """n_updates updates of n_samples candidates; returns (best_dmp, costs_per_update).

    cost(dmp) -> float is called once per candidate; or batch_cost(T, Y, YD, YDD) -> (N,)
    costs gets the rollouts of a whole batch (Y, YD, YDD of shape (N, P, n_dims), rolled
    out in parallel without the GIL, for `duration` s or the longest tau). The mean is
    evaluated before the first update and after each: costs_per_update has n_updates + 1
    values. best_dmp is the lowest-cost primitive evaluated (a sample or a mean).
    """

@overload
def rollout_batch(
    dmps: _Sequence[DiscreteDMP],
    dt: Optional[float] = None,
    duration: Optional[float] = None,
    derivatives: Literal[False] = False,
) -> Tuple[_FloatArray, _FloatArray]:
    """Roll out N DiscreteDMPs (the same n_dims) on one grid, in parallel without the GIL:
    T (P,), Y (N, P, n_dims). dt: the models' (which must agree) unless given; duration:
    the longest tau unless given. Each runs with its configured start, goal and tau;
    a DiscreteDMP with a goal_yd is refused (ValueError)."""

@overload
def rollout_batch(
    dmps: _Sequence[DiscreteDMP],
    dt: Optional[float] = None,
    duration: Optional[float] = None,
    derivatives: Literal[True] = ...,
) -> Tuple[_FloatArray, _FloatArray, _FloatArray, _FloatArray]: ...


__all__ = [
    "DiscreteDMP",
    "RhythmicDMP",
    "Obstacles",
    "Holding",
    "AdaptiveFrequency",
    "BeatTracker",
    "CartesianDMP",
    "Sequence",
    "from_json",
    "quaternions_from_matrices",
    "matrices_from_quaternions",
    "quaternions_from_rotation_vectors",
    "rotation_vectors_from_quaternions",
    "quaternions_from_axis_angle",
    "axis_angle_from_quaternions",
    "features",
    "correlation",
    "similarity",
    "dtw",
    "dtw_matrix",
    "leave_one_out",
    "Optimizer",
    "optimize",
    "rollout_batch",
    "__version__",
]
