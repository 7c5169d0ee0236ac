"""Tracking real walking with the planar HAT model: ``GaitTrackTorque-v1``, ``GaitTrackMTG-v1``.

The hat2d model (``assets/hat2d.xml`` / ``hat2d_mtg.xml``) is simulated with ground
contact (heel and toe spheres) and rewarded for following a reference gait cycle
(default: subject01's right gait cycle, 0.618-1.853 s, repeated with pelvis_tx carried
over; see :class:`~mtg_envs.envs.reference.CyclicReference`).

Actions (all in the action space's units, clipped to it; NaN raises):

* torque-driven: the 7 joint torques normalised to [-1, 1]; the peak torques are the
  motors' ``ctrlrange`` in the MJCF (250 N m for every joint);
* MTG-driven: the 14 MTG excitations in [0, 1] (flexor, extensor per joint, in the
  order of :data:`mtg_envs.mtg.HAT2D`), driving first-order activation dynamics
  (15 ms / 60 ms) unless ``activation_dynamics=False`` (then they are activations);
* ``assist=True`` appends the 3 pelvis residual actuators (tx, ty, tilt) in [-1, 1] of
  their peaks (1000 N, 2000 N, 500 N m): residual force control, penalised by
  ``assist_weight * mean(residual_action**2)``.

Observation (``observation_structure``): qpos without pelvis_tx (9), pelvis_tx minus
the reference's (1: the fore-aft tracking error, bounded where pelvis_tx is not),
qvel (10), activations (14, MTG only), gait phase (sin, cos), and the reference qpos
without pelvis_tx at ``reference_steps`` env steps ahead (9 each).

Reward: DeepMimic-style ``sum_i w_i exp(-k_i e_i)`` minus effort, with ``e`` the squared
errors of the joint angles (rad^2, summed over the 7 joints), joint velocities
((rad/s)^2), pelvis position and tilt (m^2 + rad^2), and both feet's positions (m^2,
summed); effort is the mean squared action (TD) or activation (MTG). ``info`` holds each
weighted term flat, Gymnasium-style: ``reward_pose``, ``reward_velocity``,
``reward_pelvis``, ``reward_feet``, ``reward_effort``, ``reward_assist`` (they sum to the
reward); the weights and kernels are the attribute ``reward_weights``.

Episodes: the ids are registered with ``max_episode_steps=1000`` (8 s): Gymnasium's
TimeLimit owns the horizon, ``gym.make(id, max_episode_steps=N)`` changes it. The env
terminates when the pelvis height leaves ``pelvis_height_range`` (m), the pelvis tilt is
more than ``max_tilt_error`` (rad) from the reference, the RMS joint-angle error exceeds
``max_pose_error`` (rad), the pelvis is more than ``max_tx_error`` (m) off the reference,
or the state is not finite (``info["termination"]`` names which); it truncates itself
only at the end of a non-cyclic reference window. Every step's ``info`` carries the
episode's statistics so far (thesis eq. 9 over its steps; read them at the last step,
whoever ended the episode): ``tracking_rmse_deg`` (the 7 joints, deg), ``pelvis_rmse``
(``tilt_deg``, ``tx_m``, ``ty_m``) and, with the trial's torques, ``torque_rmse`` (N m
per joint).
"""

from __future__ import annotations


import mujoco
import numpy as np
from gymnasium import spaces, utils

from ..assets_path import asset_path
from ..checks import flag, interval, positive_int, real
from ..contact.spheres import read_spheres
from ..models.planar import JOINTS, PELVIS  # noqa: F401  (the HAT's coordinate names)
from ..mtg import HAT2D, MTGOptions, MTGSet, load_table
from .base import MTGMujocoEnv
from .gait_task import REWARD_TERMS, TERMINATIONS, GaitTask, ground_lift, mean_square
from .reference import CyclicReference

#: Ground contact of the gait envs (``contact=`` kwarg): see the module docstring.
DEFAULT_CONTACT = "smooth"

DEFAULT_WEIGHTS = {"pose": (0.5, 2.0), "velocity": (0.1, 0.05), "pelvis": (0.2, 20.0),
                   "feet": (0.2, 40.0)}
"""Reward terms: name -> (weight, kernel k)."""

def default_cycle():
    """subject01's right gait cycle (needs the data; see mtg_envs.data)."""
    from ..data import subject01_trial

    return subject01_trial().gait_cycle("calcn_r")


def _load_cycle(trial, cycle_body, cyclic=True):
    from ..data import GaitTrial

    if trial is None:
        return default_cycle()
    if isinstance(trial, dict):
        known = {"coordinates", "grf", "external_loads", "inverse_dynamics"}
        unknown = set(trial) - known
        if unknown or not {"coordinates", "external_loads"} <= set(trial):
            raise ValueError(f"trial files must give 'coordinates' and 'external_loads' "
                             f"(and optionally 'grf', 'inverse_dynamics'); got {sorted(trial)}")
        trial = GaitTrial.from_files(trial["coordinates"], trial.get("grf"),
                                     trial["external_loads"], trial.get("inverse_dynamics"))
        return trial.gait_cycle(cycle_body) if cyclic else trial
    if isinstance(trial, GaitTrial):
        return trial
    raise TypeError(f"trial must be None, a GaitTrial or a dict of file paths, got "
                    f"{type(trial).__name__}")


class _GaitTrackEnv(MTGMujocoEnv):
    """Shared logic of the gait tracking environments (see the module docstring).

    Keyword arguments:
        xml_file: MJCF model; default hat2d.xml / hat2d_mtg.xml.
        frame_skip: physics steps (0.002 s) per env step; default 4 (dt = 0.008 s).
        trial: a GaitTrial gait cycle, or ``{"coordinates", "grf", "external_loads",
            "inverse_dynamics"}`` file paths (OpenSim formats; the first ``cycle_body``
            heel-strike-to-heel-strike cycle is used); default subject01.
        reward_weights: ``{term: (weight, kernel)}`` overriding :data:`DEFAULT_WEIGHTS`.
        effort_weight: weight of the effort penalty; default 0.05.
        assist, assist_weight: pelvis residual actuators and their penalty (0.1).
        reference_steps: env steps ahead of the observed reference poses; (1, 5, 10).
        pelvis_height_range, max_tilt_error, max_pose_error, max_tx_error: termination.
        reset_noise_scale: uniform noise on the initial qpos (rad, m) and qvel; 0.01.
        cyclic_reference: the trial window is a gait cycle, repeated (default); ``False``
            plays any window once (half a cycle, a stretch without a full cycle; a dict
            ``trial`` is then used whole) and truncates the episode at its end.
        reset_on_ground: raise each reset's pose (pelvis_ty, before the noise) by as much
            as the reference pose at that frame puts its lowest contact sphere into the
            floor, so that a reset stands on the floor and settles onto it (default
            False: the measured pose, whose lowest sphere is 1.0-2.5 cm below the floor
            at every frame of subject01's cycle, the spheres being placed 12-14 mm low to
            carry body weight, so that its swing toe is 0.2-0.6 cm into the floor at
            32-37 % of the cycle: a reset there trips).
        contact: ``"smooth"`` (default): the heel and toe spheres' smooth contact law,
            the one the optimal control uses (:mod:`mtg_envs.contact`); ``"mujoco"``:
            MuJoCo's soft contact between the spheres and the floor (the -v0 envs'
            contact before the smooth law existed; committed policies trained on it pin it).
    """

    metadata = {"render_modes": ["human", "rgb_array", "depth_array", "rgbd_tuple"]}
    task_family = "gait"
    dataset = "subject01"  # the example data its default trial comes from

    def __init__(self, *, n_act, mtg_kwargs, xml_file, frame_skip, trial, cycle_body,
                 reward_weights, effort_weight, assist, assist_weight, reference_steps,
                 pelvis_height_range, max_tilt_error, max_pose_error, max_tx_error,
                 reset_noise_scale, **kwargs):
        if "episode_steps" in kwargs:
            raise TypeError("episode_steps was removed in the -v1 envs: Gymnasium's TimeLimit "
                            "owns the horizon; use gym.make(id, max_episode_steps=N)")
        self._cyclic = flag("cyclic_reference", kwargs.pop("cyclic_reference", True))
        self._reset_on_ground = flag("reset_on_ground", kwargs.pop("reset_on_ground", False))
        contact = kwargs.pop("contact", DEFAULT_CONTACT)
        if contact not in ("smooth", "mujoco"):
            raise ValueError(f"contact must be 'smooth' (the contact law the optimal control "
                             f"shares) or 'mujoco' (MuJoCo's soft contact), got {contact!r}")
        mtg_kwargs = {**mtg_kwargs, "contact": contact}
        self._cycle = _load_cycle(trial, cycle_body, self._cyclic)
        weights = dict(DEFAULT_WEIGHTS)
        if reward_weights is not None and not isinstance(reward_weights, dict):
            raise TypeError(f"reward_weights must be a dict {{term: (weight, kernel)}}, got "
                            f"{type(reward_weights).__name__}")
        for k, v in (reward_weights or {}).items():
            if k not in DEFAULT_WEIGHTS:
                raise ValueError(f"unknown reward term {k!r}; terms are {list(DEFAULT_WEIGHTS)}")
            try:
                weight, kernel = v
            except (TypeError, ValueError):
                raise ValueError(f"reward_weights[{k!r}] must be (weight, kernel), got {v!r}") \
                    from None
            weights[k] = (real(f"reward_weights[{k!r}] weight", weight, low=0),
                          real(f"reward_weights[{k!r}] kernel", kernel, low=0, low_open=True))
        self.reward_weights = weights
        self._effort_weight = real("effort_weight", effort_weight, low=0)
        self._assist = flag("assist", assist)
        self._assist_weight = real("assist_weight", assist_weight, low=0)
        try:
            steps = tuple(reference_steps)
        except TypeError:
            raise ValueError(f"reference_steps must be a sequence of positive integers, got "
                             f"{reference_steps!r}") from None
        if not steps:
            raise ValueError("reference_steps must name at least one step ahead")
        self._reference_steps = tuple(positive_int("reference_steps[i]", k) for k in steps)
        self._height_range = interval("pelvis_height_range", pelvis_height_range)
        self._max_tilt = real("max_tilt_error", max_tilt_error, low=0, low_open=True)
        self._max_pose = real("max_pose_error", max_pose_error, low=0, low_open=True)
        self._max_tx = real("max_tx_error", max_tx_error, low=0, low_open=True)
        self._reset_noise_scale = real("reset_noise_scale", reset_noise_scale, low=0)
        n_obs = 9 + 1 + 10 + n_act + 2 + 9 * len(self._reference_steps)
        obs_space = spaces.Box(-np.inf, np.inf, shape=(n_obs,), dtype=np.float64)
        kwargs.setdefault("camera_name", "track")
        kwargs.setdefault("width", 480)
        kwargs.setdefault("height", 480)
        MTGMujocoEnv.__init__(self, asset_path(xml_file), frame_skip, obs_space, **mtg_kwargs,
                              **kwargs)
        m = self.model
        names = [m.joint(j).name for j in range(m.njnt)]
        if set(names) != set(PELVIS + JOINTS):
            raise ValueError(f"{xml_file}: expected the hat2d coordinates, found {names}")
        self._coordinate_names = [m.joint(j).name for j in range(m.njnt)]
        self._joint_dofs = np.array([m.joint(j).dofadr[0] for j in JOINTS])
        # the actuators that drive the 7 joints directly (motors, MTGs): their torques are
        # the joint torques compared with the trial's; qfrc_actuator would also hold the
        # smooth contact's actuators' forces projected onto the joints (J^T f)
        joint_index = {m.joint(j).id: k for k, j in enumerate(JOINTS)}
        own = [a for a in range(m.nu) if m.actuator_trntype[a] == mujoco.mjtTrn.mjTRN_JOINT
               and m.actuator_trnid[a, 0] in joint_index]
        self._joint_actuators = np.array(own, dtype=int)
        self._joint_actuator_joint = np.array(
            [joint_index[m.actuator_trnid[a, 0]] for a in own], dtype=int)
        # forces of those actuators -> joint torques (JOINTS order): their gears
        self._joint_torque_map = np.zeros((len(own), len(JOINTS)))
        self._joint_torque_map[np.arange(len(own)), self._joint_actuator_joint] = \
            m.actuator_gear[own, 0]
        self._residual_ids = np.array([m.actuator(f"{p}_residual").id for p in PELVIS])
        self._residual_peak = m.actuator_ctrlrange[self._residual_ids, 1].copy()
        self.ref = CyclicReference(self._cycle, m, self.dt, cyclic=self._cyclic)
        self.task = GaitTask(self.ref, m, reward_weights=self.reward_weights,
                             effort_weight=self._effort_weight,
                             assist_weight=self._assist_weight,
                             reference_steps=self._reference_steps,
                             height_range=self._height_range, max_tilt=self._max_tilt,
                             max_pose=self._max_pose, max_tx=self._max_tx,
                             reset_noise_scale=self._reset_noise_scale,
                             reset_lift=(ground_lift(m, self.ref, read_spheres(m))
                                         if self._reset_on_ground else None))
        self._no_act = np.zeros((1, 0))
        self._step_array = np.zeros(1, int)  # the step index as the task's batch of one
        self._no_residual = (np.zeros(3), np.zeros(()))  # _residual_ctrl without assist
        self.observation_structure = {"skipped_qpos": 1, "qpos": m.nq - 1,
                                      "pelvis_tx_error": 1, "qvel": m.nv,
                                      "activation": n_act, "phase": 2,
                                      "reference": 9 * len(self._reference_steps)}
        self._step_index = 0
        self._reset_stats()

    def _actuated_joint_torque(self) -> np.ndarray:
        """Joint torques (N m, JOINTS order) of the joint actuators after the last step."""
        return self._actuated_joint_torque_of(self.data.actuator_force[None])[0]

    def _actuated_joint_torque_of(self, force: np.ndarray) -> np.ndarray:
        """The same for a batch of ``actuator_force`` rows ``(B, nu)``: ``(B, 7)``."""
        return force[:, self._joint_actuators] @ self._joint_torque_map

    # --- episode bookkeeping -----------------------------------------------------------
    def _reset_stats(self):
        self._n = 0
        self._sq_q = np.zeros(self.model.nq)
        self._sq_tau = np.zeros(len(JOINTS))

    def episode_statistics(self) -> dict:
        """The episode's tracking errors so far (thesis eq. 9 over its steps).

        ``tracking_rmse_deg``: joint -> deg (the 7 joints); ``pelvis_rmse``: ``tilt_deg``,
        ``tx_m``, ``ty_m``; ``torque_rmse`` (with the trial's torques): joint -> N m.
        """
        return self.task.statistics(self._n, self._sq_q,
                                    self._sq_tau if self.ref.tau is not None else None)

    # --- Gymnasium API -------------------------------------------------------------------
    def reset(self, *, seed=None, options=None):
        phase = None
        if options is not None:
            if not isinstance(options, dict):
                raise TypeError(f"options must be a dict, got {type(options).__name__}")
            unknown = set(options) - {"phase"}
            if unknown:
                raise ValueError(f"unknown reset option(s) {sorted(unknown)}; known: ['phase']")
            phase = options.get("phase")
            if phase is not None:
                phase = real("phase", phase, low=0, high=1, high_open=True)
        self._phase_option = phase
        return super().reset(seed=seed)

    def reset_model(self):
        self._step_index, qpos, qvel = self.task.initial_state(self.np_random,
                                                               self._phase_option)
        self.set_state(qpos, qvel)
        self._reset_activation(self.initial_activation_at(self._step_index))
        self._reset_stats()
        return self._get_obs()

    def initial_activation_at(self, step: int):
        """The MTG activations a reset at ``step`` starts with, or None for zeros (TD, or
        ``initial_activation="zero"``)."""
        return None

    def _get_reset_info(self):
        return {"phase": self.ref.phase(self._step_index)}

    @property
    def cycle(self):
        """The trial window the reference is made of (a GaitTrial)."""
        return self._cycle

    @property
    def reference_index(self) -> int:
        """Frame of the reference cycle the current state is compared with, 0..ref.n-1."""
        return self.ref.frame(self._step_index)

    @property
    def assist(self) -> bool:
        """Whether the pelvis residual actuators (tx, ty, tilt) are on."""
        return self._assist

    @property
    def assist_peak(self) -> np.ndarray:
        """The residual actuators' peaks: N, N, N m (pelvis tx, ty, tilt)."""
        return self._residual_peak.copy()

    def assist_force(self) -> np.ndarray:
        """The residual actuators' forces over the last physics step: N, N, N m."""
        return self.data.actuator_force[self._residual_ids].copy()

    @property
    def steps_per_cycle(self) -> int:
        """Env steps of one reference gait cycle."""
        return self.ref.n

    def _act_obs(self):
        return self.activation[None] if self.n_mtg else self._no_act

    def _get_obs(self):
        d = self.data
        act = self._act_obs()
        return self.task.observe(d.qpos[None], d.qvel[None], act, self._frames())[0]

    def _frames(self):
        """The task's frames of the current step (a batch of one)."""
        self._step_array[0] = self._step_index
        return self.task.frames(self._step_array)

    def step(self, action):
        self._check_can_step()
        action = self._validate_action(action)
        effort, residual = self._apply(action)
        self._step_index += 1
        if not self._state_is_finite():  # the statistics so far, without the NaN step
            return self._diverged({**{f"reward_{k}": 0.0 for k in REWARD_TERMS},
                                   "phase": self.ref.phase(self._step_index),
                                   **self.episode_statistics()})
        d = self.data
        frames = self._frames()
        reward, terms, dq, code = self.task.evaluate(
            d.qpos[None], d.qvel[None], d.xpos[self.ref.foot_ids][None], frames,
            np.array([effort]), np.array([residual]))
        # episode statistics (thesis eq. 9)
        self._n += 1
        self._sq_q += dq[0] * dq[0]
        if self.ref.tau is not None:
            self._sq_tau += self.task.torque_error_sq(self._joint_torque()[None], frames)[0]
        reason = TERMINATIONS[int(code[0])]
        terminated = reason is not None
        info = {f"reward_{k}": float(v[0]) for k, v in terms.items()}
        info["phase"] = self.ref.phase(self._step_index)
        info.update(self.episode_statistics())
        if terminated:
            info["termination"] = reason
        truncated = not terminated and self.ref.ended(self._step_index)
        self._record_end(terminated or truncated)
        if self.render_mode == "human":
            self.render()
        self._last_obs = self.task.observe(d.qpos[None], d.qvel[None], self._act_obs(),
                                           frames)[0]
        return self._last_obs, float(reward[0]), terminated, truncated, info

    def _residual_ctrl(self, action_tail):
        """The pelvis residuals' controls (N, N, N m) and their mean square, for one action
        tail or a batch of them (zeros without assist)."""
        if not self._assist:
            batch = np.shape(action_tail)[:-1]
            return self._no_residual if not batch else (np.zeros(batch + (3,)),
                                                        np.zeros(batch))
        return action_tail * self._residual_peak, mean_square(action_tail)


def _settings(names: dict) -> dict:
    """A constructor's keyword arguments from its ``locals()`` (the signature is the list)."""
    return {k: v for k, v in names.items() if k not in ("self", "kwargs", "__class__")}


class GaitTrackTorqueEnv(_GaitTrackEnv, utils.EzPickle):
    """Torque-driven tracking: 7 normalised joint torques (+3 pelvis residuals with assist)."""

    model_kind = "TD"

    def __init__(self, *, xml_file="hat2d.xml", frame_skip=4, trial=None, cycle_body="calcn_r",
                 reward_weights=None, effort_weight=0.05, assist=False, assist_weight=0.1,
                 reference_steps=(1, 5, 10), pelvis_height_range=(0.75, 1.25),
                 max_tilt_error=0.6, max_pose_error=0.6, max_tx_error=0.5,
                 reset_noise_scale=0.01, **kwargs):
        settings = _settings(locals())
        utils.EzPickle.__init__(self, **settings, **kwargs)
        _GaitTrackEnv.__init__(self, n_act=0, mtg_kwargs={}, **settings, **kwargs)
        m = self.model
        self._motor_ids = np.array([m.actuator(f"{j}_motor").id for j in JOINTS])
        self.peak_torque = m.actuator_ctrlrange[self._motor_ids, 1].copy()
        self._ids = np.concatenate([self._motor_ids, self._residual_ids])
        self._set_action_space()

    def _set_action_space(self):
        n = 7 + (3 if getattr(self, "_assist", False) else 0)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(n,), dtype=np.float32)
        self._set_action_bounds()
        return self.action_space

    def _apply(self, action):
        residual, res_effort = self._residual_ctrl(action[7:])
        self._simulate(self._ids, np.concatenate([action[:7] * self.peak_torque, residual]))
        return float(mean_square(action[:7])), float(res_effort)

    def _joint_torque(self):
        return self._actuated_joint_torque()


_MTG_KWARGS = ("activation_dynamics", "passive", "damping", "smooth_fv", "mtg_params",
               "mtg_backend", "mtg_implicit", "initial_activation")
#: ``initial_activation=`` of the MTG gait envs: what a reset's activations are.
INITIAL_ACTIVATIONS = ("zero", "reference")


class GaitTrackMTGEnv(_GaitTrackEnv, utils.EzPickle):
    """MTG-driven tracking: 14 MTG excitations (+3 pelvis residuals with assist).

    Extra keyword arguments: ``activation_dynamics`` (default True), ``passive``,
    ``damping``, ``smooth_fv`` (:class:`~mtg_envs.mtg.MTGOptions`), ``mtg_params``
    (an MTGSet, a bundled table's name or a table file's path; default
    :data:`~mtg_envs.mtg.HAT2D`, thesis Table 3), ``mtg_backend`` (``"auto"``: the MuJoCo
    plugin where it builds, else the Python MTGs; ``"plugin"``, ``"native"``, ``"numpy"``:
    :class:`~mtg_envs.envs.base.MTGMujocoEnv`), ``mtg_implicit`` (default True: the MTGs' velocity
    dependence integrated implicitly, :mod:`mtg_envs.actuation`), ``initial_activation``
    (``"zero"``, the default: every reset starts with the MTGs off; ``"reference"``: with
    the activations that give the reference's torques on the reference state at the reset's
    frame, :func:`mtg_envs.mtg.activations_for`, the pulling MTG of each joint only,
    passive elements and damping left out; needs the trial's torques).
    """

    model_kind = "MTG"

    def __init__(self, *, xml_file="hat2d_mtg.xml", frame_skip=4, trial=None,
                 cycle_body="calcn_r", reward_weights=None, effort_weight=0.05, assist=False,
                 assist_weight=0.1, reference_steps=(1, 5, 10),
                 pelvis_height_range=(0.75, 1.25), max_tilt_error=0.6, max_pose_error=0.6,
                 max_tx_error=0.5, reset_noise_scale=0.01, activation_dynamics=True,
                 passive=False, damping=False, smooth_fv=False, mtg_params: MTGSet = HAT2D,
                 mtg_backend="auto", mtg_implicit=True, initial_activation="zero",
                 **kwargs):
        settings = _settings(locals())
        utils.EzPickle.__init__(self, **settings, **kwargs)
        for k in _MTG_KWARGS:
            settings.pop(k)
        table = load_table(mtg_params)  # a table, a bundled name or a JSON path
        mtg_kwargs = dict(mtgs=table, activation_dynamics=activation_dynamics,
                          mtg_backend=mtg_backend, mtg_implicit=mtg_implicit,
                          mtg_options=MTGOptions(passive=passive, damping=damping,
                                                 smooth_fv=smooth_fv))
        _GaitTrackEnv.__init__(self, n_act=2 * len(table.joints), mtg_kwargs=mtg_kwargs,
                               **settings, **kwargs)
        self._damping = flag("damping", damping)
        self._set_action_space()
        self._initial_activation = self._reference_activations(
            initial_activation, smooth_fv, activation_dynamics)

    def _reference_activations(self, kind, smooth_fv, activation_dynamics):
        """Per reference frame, the activations of ``initial_activation="reference"``."""
        if kind not in INITIAL_ACTIVATIONS:
            raise ValueError(f"initial_activation must be one of {INITIAL_ACTIVATIONS}, got "
                             f"{kind!r}")
        if kind == "zero":
            return None
        if not activation_dynamics:
            raise ValueError('initial_activation="reference" needs activation_dynamics=True: '
                             "without them the actions are the activations, no state to start")
        if self.ref.tau is None:
            raise ValueError('initial_activation="reference" needs the trial\'s joint '
                             "torques (its inverse dynamics), and this reference has none")
        from ..mtg import activations_for

        m, P = self.model, self._mtgs.arrays()
        qpos = [m.joint(j).qposadr[0] for j in self._mtgs.joint_names]
        dofs = [m.joint(j).dofadr[0] for j in self._mtgs.joint_names]
        opts = MTGOptions(smooth_fv=smooth_fv)
        return np.array([activations_for(self.ref.q[f, qpos], self.ref.qdot[f, dofs],
                                         self.ref.tau[f, dofs], P, opts)
                         for f in range(self.ref.n)])

    def initial_activation_at(self, step: int):
        if self._initial_activation is None:
            return None
        return self._initial_activation[self.ref.index(step)[0]].copy()

    def _set_action_space(self):
        n_mtg = 2 * len(self._mtgs.joints)
        if getattr(self, "_assist", False):
            low = np.r_[np.zeros(n_mtg), -np.ones(3)].astype(np.float32)
        else:
            low = np.zeros(n_mtg, dtype=np.float32)
        self.action_space = spaces.Box(low, np.ones_like(low), dtype=np.float32)
        self._set_action_bounds()
        return self.action_space

    def _apply(self, action):
        n = self.n_mtg
        residual, res_effort = self._residual_ctrl(action[n:])
        self._simulate(self._residual_ids, residual, action[:n])
        return float(mean_square(self.activation)), float(res_effort)

    def _joint_torque(self):
        tau = self._actuated_joint_torque()
        if self._damping:
            tau = tau + self.data.qfrc_passive[self._joint_dofs]
        return tau
