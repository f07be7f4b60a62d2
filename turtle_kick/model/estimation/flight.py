"""
The ball state at the first observation of a seen track, by robust least squares (section II).

A track is M observation times t_i and noisy ball-centre positions p_i (base_link). The estimate
is the state q at t_0, the time of the first inlier, that minimises

    sum_i rho(|W_i (p_i - P(q, t_i - t_0))|^2 / sigma^2),   W_i = sigma Sigma_i^(-1/2)

where P is the free-ball model the given :class:`~turtle_kick.model.ball.Ball` flies, through
its one entry point :func:`~turtle_kick.model.ball.path.ball_path` (the paper's flight, eq. 1,
and grip bounces, eq. 12, in closed form; with air or slipping bounces the integrated path), so
one fit runs across every bounce in the track. In air, a flight that stays above the floor over
the track is flown by the fast in-flight scheme of :mod:`~turtle_kick.model.air.flight`
instead (the same law, within 0.1 mm, 3-10x faster per path). Sigma_i is the noise
covariance of observation i: sigma^2 I by default (isotropic, W_i = I), or a camera's
(``camera``, e.g. an :class:`~turtle_kick.model.estimation.observations.ObservationModel`: more
noise along the viewing ray than across it), with sigma its RMS per coordinate. Whitening each
residual with W_i makes the fit the efficient one for that noise while the robust loss, the
outlier gate (a Mahalanobis distance) and the residual checks keep their scale sigma. How:

1. *Start*: a robust straight-gravity fit (x = x_0 + v t, z - g t^2 / 2 linear) on the first
   0.1 s of the track.
2. *Continuation*: the full model fitted (``scipy.optimize.least_squares``, trust-region
   reflective, soft-L1 loss with scale sigma, z >= R_b) on windows that double from 0.1 s to the
   whole track, each from the previous optimum: a bounce enters the fit only once the arc before
   it is known, so the bounce time is never far off.
3. *What is fitted*: position and velocity always; a spin component (and a requested ball field)
   only where the track can see it, i.e. where a typical value of it (20 rad/s) moves the
   predicted track by more than sigma in total. In the airless model only a bounce shows the
   spin w_x, w_y (eq. 12) and nothing shows w_z; in air the lift shows it in flight too. What
   the track cannot see keeps ``spin`` (default 0) with an infinite variance.
4. *Outliers*: a point whose residual is more than ``max_outlier_sigma`` times the noise scale
   (the larger of ``noise`` and the residuals' robust spread) from the robust fit is an outlier.
5. *Final fit*: plain least squares on the inliers from t_0 = the first inlier's time; the
   covariance is s^2 (J^T J)^-1 with J the Jacobian at the optimum and s^2 the residuals'
   variance per coordinate (sum r^2 / (3 n - p)), both whitened: (J^T Sigma^-1 J)^-1 when the
   noise is as stated. :func:`cramer_rao` is the same covariance at a given (true) state with
   the noise known: the least any unbiased estimate of that track can scatter.

A track that cannot determine the state raises :class:`EstimationError` saying why: too few
points, times that do not increase, too few points agreeing with one flight, residuals far above
the noise (a track without gravity's curvature), no flight (the ball stays on the floor), a span
too short for the velocity, or fitted quantities the track cannot tell apart.
"""
from __future__ import annotations

import contextlib
from dataclasses import dataclass, fields, replace

import numpy as np
from turtle_kick.model.air.flight import flight_positions
from turtle_kick.model.ball import Ball
from turtle_kick.model.ball.path import ball_path, bounce_events
from turtle_kick.model.ball.state import Y

MIN_POINTS = 5
#: Most points of a track (assumed: 10 s at 200 Hz): the fit's work grows with them.
MAX_POINTS = 2000
#: s, the longest track span (assumed: a kick's flight and bounces last a few seconds; times in
#: ms or ns span thousands): the fit's windows and bounces grow with it.
MAX_SPAN = 10.0
#: m, the largest |coordinate| of an observation (assumed: a field is tens of metres across).
MAX_COORDINATE = 1e3
#: m/s, the fastest start of a track (assumed: a kick is below 15 m/s).
MAX_SPEED = 100.0
DEFAULT_NOISE = 0.015      # m per coordinate, without a camera
START_WINDOW = 0.1          # s of track for the straight-gravity start and the first fit
SPIN_SCALE = 20.0           # rad/s, a typical kick spin: the scale of the visibility test
WINDOW_TOLERANCE = 1e-4     # relative tolerances of the fits on the windows before the last
MAX_SPIN = 150.0            # rad/s, bound of a fitted spin component (kicks stay far below)
BALL_SCALE = 0.1            # typical change of a fitted ball field (relative, of its value)
MAX_VELOCITY_SD = 1.0       # m/s: a velocity less certain than this is not determined
MAX_RMS_NOISE = 3.0         # a fit whose residual rms exceeds this times the noise is refused
CHI3_MEDIAN = 1.5382        # median |r| / sigma of a 3-D Gaussian residual (chi, 3 dof)
MAX_CONDITION = 1e10        # of the column-normalised J^T J: beyond it, parameters are tied
BALL_BOUNDS = {'restitution': (0.05, 0.99), 'alpha': (0.05, 5.0),
               'spin_z_restitution': (0.0, 1.0)}
STATE_NAMES = ('x', 'y', 'z', 'vx', 'vy', 'vz', 'wx', 'wy', 'wz')


class EstimationError(ValueError):
    """A track that cannot determine the state: the message says why."""


class _Tied(EstimationError):
    """Fitted parameters the track cannot tell apart; ``weakest`` is their direction."""

    def __init__(self, message, weakest):
        super().__init__(message)
        self.weakest = weakest


@dataclass(frozen=True)
class FlightEstimate:
    """
    The estimated ball state at ``time`` and how well the track determines it.

    ``state`` (9,) at ``time`` (the first inlier's time, the track's clock); ``covariance``
    (9, 9) of ``state`` (a component the track cannot see keeps its prior value with an infinite
    variance and no correlation); ``residual_rms`` [m] per coordinate over the inliers;
    ``outliers`` indices into the input track; ``bounces`` inside the track, each
    ``{'time', 'position': [3], 'before': [9], 'after': [9]}``; ``ball`` the ball the fit ended
    with; ``parameters`` fitted ball field -> (value, standard deviation); ``used`` the number of
    inliers.
    """

    state: np.ndarray
    time: float
    covariance: np.ndarray
    residual_rms: float
    outliers: tuple[int, ...]
    bounces: tuple[dict, ...]
    ball: Ball
    parameters: dict
    used: int

    @property
    def standard_deviation(self) -> np.ndarray:
        """Return the standard deviation of each state component (inf: not seen)."""
        return np.sqrt(np.diag(self.covariance))


class _Model:
    """The track's positions as a function of the fitted parameters (free state + ball fields)."""

    def __init__(self, dt, ball: Ball, prior, free_state, ball_fields, anchor=None,
                 whiten=None):
        self.dt = dt
        # W_i (M, 3, 3) of the module docstring: the identity for isotropic noise.
        self.whiten = np.broadcast_to(np.eye(3), (len(dt), 3, 3)) if whiten is None else whiten
        self.ball = ball
        self.prior = np.array(prior, dtype=float)
        self.free = np.array(free_state, dtype=int)
        self.fields = tuple(ball_fields)
        # A soft prior on the spin: (centre (3,), weight = noise / its standard deviation).
        self.anchor = anchor
        self.anchored = (np.flatnonzero(self.free >= 6) if anchor is not None
                         else np.zeros(0, dtype=int))

    def anchor_residual(self, p) -> np.ndarray:
        """Return the spin prior's residuals, in metres like the track's (none without it)."""
        if self.anchor is None:
            return np.zeros(0)
        centre, weight = self.anchor
        return weight * (p[self.anchored] - centre[self.free[self.anchored] - 6])

    def anchor_jacobian(self, size: int) -> np.ndarray:
        rows = np.zeros((self.anchored.size, size))
        if self.anchor is not None:
            rows[np.arange(self.anchored.size), self.anchored] = self.anchor[1]
        return rows

    def start(self) -> np.ndarray:
        return np.concatenate([self.prior[self.free],
                               [getattr(self.ball, name) for name in self.fields]])

    def bounds(self):
        low = np.full(self.free.size + len(self.fields), -np.inf)
        high = np.full_like(low, np.inf)
        low[np.flatnonzero(self.free == 2)] = self.ball.radius
        spin = np.flatnonzero(self.free >= 6)
        low[spin], high[spin] = -MAX_SPIN, MAX_SPIN
        for i, name in enumerate(self.fields):
            low[self.free.size + i], high[self.free.size + i] = BALL_BOUNDS.get(name, (0, np.inf))
        return low, high

    def unpack(self, p):
        q = self.prior.copy()
        q[self.free] = p[:self.free.size]
        q[2] = max(q[2], self.ball.radius)
        ball = replace(self.ball, **dict(zip(self.fields, map(float, p[self.free.size:]))))
        return q, ball

    def positions(self, p) -> np.ndarray:
        q, ball = self.unpack(p)
        return _flown(q, ball, self.dt)[0]

    def residual(self, p, positions) -> np.ndarray:
        """Return the whitened residuals W_i (P_i - p_i) of the track's positions. (3 M,)."""
        return np.einsum('mij,mj->mi', self.whiten, self.positions(p) - positions).ravel()

    def whitened_jacobian(self, p) -> np.ndarray:
        """Return the Jacobian of :meth:`residual`. (3 M, P)."""
        jac = self.jacobian(p).reshape(len(self.dt), 3, -1)
        return np.einsum('mij,mjp->mip', self.whiten, jac).reshape(3 * len(self.dt), -1)

    def jacobian(self, p) -> np.ndarray:
        """
        Forward differences, the state columns in one batch; x0 and y0 exact. (3 M, P).

        Neither the forces nor the floor depend on where the ball is in the horizontal plane:
        a kick from (x0 + d, y0) flies the same path moved by d, so those columns are unit
        vectors and only the other components are flown.
        """
        q, ball = self.unpack(p)
        steps = 1e-7 * np.maximum(1.0, np.abs(p))
        flown = np.flatnonzero(self.free > Y)
        batch = np.repeat(q[None], flown.size + 1, axis=0)
        batch[np.arange(1, flown.size + 1), self.free[flown]] += steps[flown]
        moved, fast = _flown(batch, ball, self.dt)
        shifts = {int(j): (moved[k + 1] - moved[0]).ravel() / steps[j]
                  for k, j in enumerate(flown)}
        columns = []
        for j, component in enumerate(self.free):
            if component > Y:
                columns.append(shifts[j])
            else:
                unit = np.zeros_like(moved[0])
                unit[:, component] = 1.0
                columns.append(unit.ravel())
        for i, name in enumerate(self.fields):
            j = self.free.size + i
            shifted = replace(ball, **{name: getattr(ball, name) + steps[j]})
            columns.append((_flown(q, shifted, self.dt, fast)[0] - moved[0]).ravel() / steps[j])
        return np.stack(columns, axis=-1)


def _flown(q, ball: Ball, dt, fast: bool | None = None):
    """
    Return the positions (..., M, 3) of states q (..., 9) at dt (M,), and how they were flown.

    In air by :func:`~turtle_kick.model.air.flight.flight_positions` where every state stays
    above the floor at every time (``fast`` None: decide; True/False: as a Jacobian's base
    did, so that its differences never mix two schemes), else by ``ball_path``.
    """
    if ball.in_air and fast is not False:
        positions = flight_positions(q, ball, dt)
        if fast or np.all(positions[..., 2] > ball.radius):
            return positions, True
    return ball_path(q, ball).states_at(dt)[..., 0:3], False


@contextlib.contextmanager
def _diverged():
    """Turn an overflow or a NaN of the model (a fit run off to no flight) into EstimationError."""
    try:
        with np.errstate(over='ignore', invalid='ignore'):   # a step to them is refused
            yield
    except EstimationError:
        raise
    except (ArithmeticError, ValueError) as error:
        raise EstimationError(f'the fit ran off to no ball flight ({error})') from None


def _check_track(times, positions):
    times = np.asarray(times, dtype=float)
    positions = np.asarray(positions, dtype=float)
    if times.ndim != 1 or positions.shape != (times.size, 3):
        raise EstimationError(f'a track is M times and M x 3 positions, got shapes {times.shape} '
                              f'and {positions.shape}')
    if not (np.isfinite(times).all() and np.isfinite(positions).all()):
        raise EstimationError('the track holds non-finite times or positions')
    if times.size < MIN_POINTS:
        raise EstimationError(f'too few points: {times.size} (a flight needs at least '
                              f'{MIN_POINTS})')
    if times.size > MAX_POINTS:
        raise EstimationError(f'too many points: {times.size} (at most {MAX_POINTS})')
    if np.abs(positions).max() > MAX_COORDINATE:
        raise EstimationError(f'a position beyond {MAX_COORDINATE:g} m: not a ball on a field '
                              '(positions in metres?)')
    if np.any(np.diff(times) <= 0):
        raise EstimationError('the track times must increase strictly')
    if times[-1] - times[0] > MAX_SPAN:
        raise EstimationError(f'the track spans {times[-1] - times[0]:.3g} s, more than '
                              f'{MAX_SPAN:g} s (times in seconds?)')
    return times, positions


def _straight_gravity_start(dt, positions, ball: Ball, noise: float) -> np.ndarray:
    """State at dt = 0 from a robust fit of x = x0 + v t, z = z0 + v_z t - g t^2 / 2."""
    window = max(np.searchsorted(dt, START_WINDOW, side='right'), MIN_POINTS)
    t, p = dt[:window], positions[:window].copy()
    p[:, 2] += 0.5 * ball.gravity * t * t
    design = np.stack([np.ones_like(t), t], axis=-1)
    coefficients = np.linalg.lstsq(design, p, rcond=None)[0]

    def residual(c):
        return (design @ c.reshape(2, 3) - p).ravel()

    from scipy.optimize import least_squares   # loaded on the first fit: a node starts faster
    c = least_squares(residual, coefficients.ravel(), loss='soft_l1', f_scale=noise).x
    c = c.reshape(2, 3)
    q = np.zeros(9)
    q[0:3], q[3:6] = c[0], c[1]
    q[2] = max(q[2], ball.radius)
    return q


def _visible(model: _Model, p, noise: float) -> np.ndarray:
    """Whether a typical value of each state component and ball field shows in the track."""
    q, ball = model.unpack(p)
    full = _Model(model.dt, ball, q, np.arange(9), model.fields, whiten=model.whiten)
    jac = full.whitened_jacobian(full.start())
    scale = np.concatenate([np.full(6, np.inf), np.full(3, SPIN_SCALE),
                            [BALL_SCALE * max(abs(getattr(ball, n)), 1e-3) for n in model.fields]])
    return np.linalg.norm(jac, axis=0) * scale > noise


def _fit(model: _Model, positions, noise: float, loss: str, tolerance: float = 1e-8):
    low, high = model.bounds()
    start = np.clip(model.start(), low, high)

    def residual(p):
        return np.concatenate([model.residual(p, positions), model.anchor_residual(p)])

    def jacobian(p):
        return np.vstack([model.whitened_jacobian(p), model.anchor_jacobian(p.size)])

    from scipy.optimize import least_squares
    return least_squares(residual, start, jac=jacobian, bounds=(low, high), loss=loss,
                         f_scale=noise, x_scale='jac', method='trf', max_nfev=200,
                         ftol=tolerance, xtol=tolerance, gtol=tolerance)


def _select(dt, ball, q, fit_ball, prior_spin, fixed_spin, noise, anchor=None, whiten=None):
    """
    Build a model fitting position, velocity, the visible spin and the requested ball fields.

    Visibility is judged at the prior spin (in air the lift saturates with the spin ratio, so a
    large spin estimate would hide itself); a spin component that is not fitted is the prior.
    """
    q = q.copy()
    probe_state = q.copy()
    probe_state[6:9] = prior_spin
    probe = _Model(dt, ball, probe_state, np.arange(9), fit_ball, whiten=whiten)
    visible = _visible(probe, probe.start(), noise)
    free = [i for i in range(9) if i < 6 or anchor is not None or (not fixed_spin and visible[i])]
    hidden = [i for i in range(6, 9) if i not in free]
    q[hidden] = prior_spin[np.array(hidden, dtype=int) - 6]
    return _Model(dt, ball, q, free, fit_ball, anchor, whiten), visible[9:]


def _fit_windows(dt, positions, ball, q, fit_ball, prior_spin, fixed_spin, noise, anchor,
                 whiten):
    """Step 2 of the module docstring: fits on doubling windows, robust loss. -> (q, ball)."""
    window = START_WINDOW
    while True:
        inside = dt <= window
        if inside.sum() < MIN_POINTS:
            inside[:MIN_POINTS] = True
        last = bool(inside.all())
        model, _ = _select(dt[inside], ball, q, fit_ball if last else (), prior_spin,
                           fixed_spin, noise, anchor, whiten[inside])
        # A window only leads the next one there: no need to converge tightly before the last.
        tolerance = 1e-8 if last else WINDOW_TOLERANCE
        q, ball = model.unpack(_fit(model, positions[inside], noise, 'soft_l1', tolerance).x)
        if last:
            return q, ball
        window *= 2.0


def _covariance(model: _Model, jac, s2: float):
    """s^2 (J^T J)^-1 for the fitted parameters (step 5 of the module docstring)."""
    norms = np.linalg.norm(jac, axis=0)
    if np.any(norms == 0):
        raise EstimationError('the track does not depend on '
                              f'{_names(model)[int(np.argmin(norms))]}')
    normalised = jac / norms
    information = normalised.T @ normalised
    if np.linalg.cond(information) > MAX_CONDITION:
        weakest = np.linalg.eigh(information)[1][:, 0]
        tied = [_names(model)[i] for i in np.flatnonzero(np.abs(weakest) > 0.3)]
        raise _Tied(f'the track cannot tell {" and ".join(tied)} apart (hold some of them '
                    'fixed)', weakest)
    inverse = np.linalg.inv(information) / np.outer(norms, norms)
    return s2 * inverse


def _without_tied_spin(model: _Model, p, tied: _Tied, prior_spin) -> _Model:
    """Return ``model`` holding the spin component most in the tied direction at its prior."""
    worst = int(np.argmax(np.abs(tied.weakest)))
    if worst >= model.free.size or model.free[worst] < 6:
        raise tied
    q, _ = model.unpack(p)
    q[model.free[worst]] = prior_spin[model.free[worst] - 6]
    return _Model(model.dt, model.ball, q, np.delete(model.free, worst), model.fields,
                  model.anchor, model.whiten)


def _final_fit(model: _Model, positions, noise: float, prior_spin):
    """
    Fit with the plain loss; while the fit ties a spin component to others, hold it at its prior.

    In air a spin along the velocity gives no lift, so the track sees only the spin across it;
    the component that carries most of the unseen direction is held (step 5). -> (model,
    result, covariance of the fitted parameters).
    """
    while True:
        result = _fit(model, positions, noise, 'linear')
        rms = float(np.sqrt(np.mean(result.fun[:positions.size] ** 2)))
        if rms > MAX_RMS_NOISE * noise:
            raise EstimationError(f'the track does not follow a free ball flight: residual rms '
                                  f'{rms:.3g} m per coordinate against a noise of {noise:.3g} m '
                                  '(no gravity curvature, or more noise than stated?)')
        dof = max(result.jac.shape[0] - result.jac.shape[1], 1)
        try:
            return model, result, _covariance(model, result.jac, float(result.fun @ result.fun)
                                              / dof)
        except _Tied as tied:
            model = _without_tied_spin(model, result.x, tied, prior_spin)


def _names(model: _Model):
    return [STATE_NAMES[i] for i in model.free] + list(model.fields)


def _bounces(q, ball, t0, span) -> tuple[dict, ...]:
    events = bounce_events(ball_path(q[None], ball), span)
    return tuple({'time': t0 + float(events.time[0, i]), 'position': events.before[0, i, 0:3],
                  'before': events.before[0, i], 'after': events.after[0, i]}
                 for i in range(int(events.count[0])))


def _noise_scale(noise, camera) -> float:
    """Return sigma: ``noise`` (default 1.5 cm) or the camera's RMS noise, never both."""
    if camera is not None and noise is not None:
        raise ValueError('give the noise or a camera (which has its own noise), not both')
    sigma = DEFAULT_NOISE if camera is None and noise is None else (
        noise if camera is None else camera.noise)
    if not sigma > 0:
        raise ValueError('the noise must be > 0')
    return float(sigma)


def _whitening(positions, sigma: float, camera) -> np.ndarray:
    """Return W_i = sigma Sigma_i^(-1/2) at the positions (M, 3): (M, 3, 3)."""
    if camera is None:
        return np.broadcast_to(np.eye(3), (len(positions), 3, 3))
    values, vectors = np.linalg.eigh(camera.covariance(positions))
    if not (np.all(np.isfinite(values)) and np.all(values > 0)):
        raise EstimationError('the camera gives no noise covariance at some track points (a '
                              'point at the camera itself?)')
    return sigma * np.einsum('mij,mj,mkj->mik', vectors, values ** -0.5, vectors)


def _full_covariance(model: _Model, cov_p) -> np.ndarray:
    """Return the (9, 9) state covariance: what is not fitted has an infinite variance."""
    covariance = np.zeros((9, 9))
    covariance[np.ix_(model.free, model.free)] = cov_p[:model.free.size, :model.free.size]
    fixed = np.setdiff1d(np.arange(9), model.free)
    covariance[fixed, fixed] = np.inf
    return covariance


def estimate_flight(times, positions, ball: Ball, *, fit_ball: tuple[str, ...] = (),
                    noise: float | None = None, max_outlier_sigma: float = 5.0,
                    spin=None, spin_sd: float | None = None, camera=None) -> FlightEstimate:
    """
    Estimate q0 at the first inlier's time from a track (M,), (M, 3) (module docstring).

    ``ball`` is the free-ball model to fly; ``fit_ball`` names its fields to fit as well (e.g.
    'restitution', 'alpha'); ``noise`` [m] is the isotropic observation noise per coordinate
    (default 1.5 cm); ``camera`` instead gives each observation's noise covariance
    (``camera.covariance(positions)`` -> (M, 3, 3), and ``camera.noise`` its RMS per coordinate:
    an :class:`~turtle_kick.model.estimation.observations.ObservationModel`). ``spin``
    (3,) holds the spin fixed at that value instead of fitting what the track shows of it (the
    launch spin and alpha only show together, in the velocity after the first bounce: fitting
    alpha needs a known spin, and so does a ball that stays on the floor). With ``spin_sd``
    [rad/s] the spin is instead fitted with a Gaussian prior of that standard deviation around
    ``spin`` (default 0): all three components, each as well as the track and the prior know it
    (what a planner's predicted kick spin is worth). Raises :class:`EstimationError` for a track
    that cannot determine the state.
    """
    times, positions = _check_track(times, positions)
    noise = _noise_scale(noise, camera)
    if not max_outlier_sigma > 0:
        raise ValueError('max_outlier_sigma must be > 0')
    known = {f.name for f in fields(Ball)}
    unknown = [name for name in fit_ball if name not in known]
    if unknown:
        raise ValueError(f'unknown ball field(s) to fit: {", ".join(unknown)}')
    fit_ball = tuple(fit_ball)
    dt = times - times[0]
    prior_spin = np.zeros(3) if spin is None else np.asarray(spin, dtype=float).reshape(3)
    if spin_sd is not None and not spin_sd > 0:
        raise ValueError('spin_sd must be > 0')
    anchor = None if spin_sd is None else (prior_spin, noise / spin_sd)
    fixed_spin = spin is not None and anchor is None
    with _diverged():   # a fit run off to an absurd state overflows or turns NaN
        q = _straight_gravity_start(dt, positions, ball, noise)
        speed = float(np.linalg.norm(q[3:6]))
        if speed > MAX_SPEED:
            raise EstimationError(f'the track starts at {speed:.3g} m/s, faster than '
                                  f'{MAX_SPEED:g} m/s: not a kicked ball')
        q[6:9] = prior_spin
        q, fitted_ball = _fit_windows(dt, positions, ball, q, fit_ball, prior_spin, fixed_spin,
                                      noise, anchor, _whitening(positions, noise, camera))

        # Step 4: outliers of the robust fit, by their Mahalanobis distance (in noise scales).
        predicted = _flown(q, fitted_ball, dt)[0]
        whiten = _whitening(predicted, noise, camera)
        residual = np.linalg.norm(np.einsum('mij,mj->mi', whiten, predicted - positions),
                                  axis=1)
        spread = np.median(residual) / CHI3_MEDIAN
        threshold = max_outlier_sigma * max(noise, spread)
        inlier = residual <= threshold
        used = int(inlier.sum())
        if used < max(MIN_POINTS, 0.5 * times.size):
            raise EstimationError(f'only {used} of {times.size} points agree with one free ball '
                                  f'flight within {threshold:.3g} m (a track with no gravity '
                                  'curvature, or not one ball?)')
        first = int(np.argmax(inlier))
        t0 = float(times[first])
        q = ball_path(q, fitted_ball).states_at([t0 - times[0]])[0]
        kept_dt = times[inlier] - t0
        kept = positions[inlier]
        if spin is None and anchor is None and np.max(kept[:, 2]) - ball.radius < 2 * noise:
            raise EstimationError('the track shows no flight (the ball stays within '
                                  f'{2 * noise:.3g} m of the floor, no curvature): its velocity '
                                  'and spin cannot be told apart (hold the spin to estimate it)')

        # Step 5: plain least squares on the inliers, covariance from the Jacobian.
        model, shown = _select(kept_dt, fitted_ball, q, fit_ball, prior_spin, fixed_spin, noise,
                               anchor, whiten[inlier])
        hidden = [name for name, seen in zip(fit_ball, shown) if not seen]
        if hidden:
            raise EstimationError(f'the track cannot determine {", ".join(hidden)} (the positions '
                                  'hardly depend on it: no bounce in the track?)')
        model, result, cov_p = _final_fit(model, kept, noise, prior_spin)
        q, fitted_ball = model.unpack(result.x)
        rms = float(np.sqrt(np.mean((model.positions(result.x) - kept) ** 2)))
        covariance = _full_covariance(model, cov_p)
        velocity_sd = np.sqrt(np.diag(covariance)[3:6])
        if np.any(velocity_sd > MAX_VELOCITY_SD):
            raise EstimationError(f'the track (spanning {times[-1] - times[0]:.3g} s) is too '
                                  f'short to determine the velocity (standard deviation up to '
                                  f'{velocity_sd.max():.2g} m/s)')
        sd = np.sqrt(np.diag(cov_p))
        parameters = {name: (getattr(fitted_ball, name), float(sd[model.free.size + i]))
                      for i, name in enumerate(fit_ball)}
        return FlightEstimate(
            state=q, time=t0, covariance=covariance, residual_rms=rms,
            outliers=tuple(int(i) for i in np.flatnonzero(~inlier)),
            bounces=_bounces(q, fitted_ball, t0, float(kept_dt[-1])), ball=fitted_ball,
            parameters=parameters, used=used)


def cramer_rao(times, state, ball: Ball, *, noise: float | None = None, camera=None,
               spin_sd: float | None = None, hold_spin: bool = False) -> np.ndarray:
    """
    Return the Cramer-Rao bound (9, 9) of the state at ``times[0]`` from a track of ``state``.

    ``state`` (9,) is the true state at ``times[0]``, ``ball`` the true ball; the noise is
    ``noise`` or ``camera`` as in :func:`estimate_flight` (known, not estimated). The bound is
    the estimator's own covariance (J^T Sigma^-1 J)^-1 at the truth, fitting what it fits:
    position, velocity and the spin the track shows (all of it with a prior of ``spin_sd``
    around the true spin; none of it with ``hold_spin``, the spin known); what it cannot see
    has an infinite variance.
    """
    times = np.asarray(times, dtype=float)
    state = np.asarray(state, dtype=float)
    noise = _noise_scale(noise, camera)
    dt = times - times[0]
    whiten = _whitening(ball_path(state, ball).states_at(dt)[:, 0:3], noise, camera)
    anchor = None if spin_sd is None else (state[6:9], noise / spin_sd)
    model, _ = _select(dt, ball, state, (), state[6:9], hold_spin, noise, anchor, whiten)
    while True:
        p = model.start()
        jac = np.vstack([model.whitened_jacobian(p), model.anchor_jacobian(p.size)])
        try:
            return _full_covariance(model, _covariance(model, jac, noise ** 2))
        except _Tied as tied:
            model = _without_tied_spin(model, p, tied, state[6:9])
