/* mtg_envs.mtg: a muscle torque generator (MTG) as a MuJoCo actuator plugin.
 *
 * One plugin actuator is one MTG (a flexor or an extensor) on a hinge or slide joint
 * (joint transmission, gear 1). Its ctrl is the MTG's excitation in [0, 1]; with
 * actdim="1" its act is the activation, driven by first-order activation dynamics,
 * with actdim="0" (default) the activation is the ctrl itself.
 *
 * The equations are not written here: mtg_torque, mtg_torque_smooth and
 * mtg_activation_rate are CasADi's C code generation of mtg_envs.plugin.functions
 * (the library's one MTG implementation), compiled together with this file by
 * mtg_envs.plugin.build, which also writes mtg_plugin_config.h (attribute names,
 * defaults, parameter layout and work sizes, taken from the Python tables).
 *
 * Implicit velocity treatment: the MTG torque is linearised in the joint velocity,
 * tau(qdot) ~ tau_k + s (qdot - qdot_k) with s = min(dtau/dqdot, 0). The plugin's own
 * force is the intercept tau_k - s qdot_k; its damper, a
 * <general gaintype="affine" gainprm="0 0 -1"/> actuator on the same joint whose force
 * is -ctrl * qdot, gets ctrl = -s (and its force, computed by MuJoCo before the
 * plugins, is rewritten with that ctrl). The forces add up to tau_k exactly, and
 * MuJoCo's implicit/implicitfast integrators take the damper's velocity derivative
 * into the step: the same scheme as mtg_envs.actuation.MTGActuation. damper="none"
 * writes the plain torque (explicit).
 *
 * All state lives in mjData (plugin_data, ctrl, act), so one mjModel serves many
 * mjData in threads (mujoco.rollout). */

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <mujoco/mujoco.h>

#include "mtg_plugin_config.h"
#include "plugin_common.h"

typedef struct {
  int actuator;     /* the MTG's actuator id */
  int damper;       /* its damper's actuator id, or -1 (explicit) */
  int qpos, dof;    /* joint addresses */
  int ctrl, act;    /* ctrl address; act address or -1 (activation = ctrl) */
  int smooth;       /* C2-blended force-velocity curve */
  int limited;      /* clamp the excitation to ctrlrange */
  mjtNum lo, hi;    /* ctrlrange */
  mjtNum tau_act, tau_deact;
  casadi_real p[MTG_NPARAM];
} mtg_instance;

/* --- configuration ------------------------------------------------------------------ */

static int configure(const mjModel* m, int instance, void* state, char* err, int nerr) {
  mtg_instance* s = (mtg_instance*) state;
  int a = s->actuator = mtg_envs_own_actuator(m, instance, err, nerr);
  if (a < 0) return 1;
  const char* name = mj_id2name(m, mjOBJ_ACTUATOR, a);
  if (!name) name = "(unnamed)";
  if (m->actuator_trntype[a] != mjTRN_JOINT)
    FAIL("actuator %s: an MTG needs a joint transmission (joint=\"...\")", name);
  int joint = m->actuator_trnid[2*a];
  if (m->jnt_type[joint] != mjJNT_HINGE && m->jnt_type[joint] != mjJNT_SLIDE)
    FAIL("actuator %s: joint %s must be a hinge or slide joint", name,
         mj_id2name(m, mjOBJ_JOINT, joint));
  if (m->actuator_gear[6*m->actuator_outadr[a]] != 1)
    FAIL("actuator %s: gear must be 1 (the MTG torque is in N m about the joint)", name);
  s->qpos = m->jnt_qposadr[joint];
  s->dof = m->jnt_dofadr[joint];
  s->ctrl = m->actuator_ctrladr[a];
  if (m->actuator_actnum[a] > 1)
    FAIL("actuator %s: actdim must be 0 (activation = ctrl) or 1 (activation dynamics), "
         "got %d", name, m->actuator_actnum[a]);
  s->act = m->actuator_actnum[a] == 1 ? m->actuator_actadr[a] : -1;
  s->limited = m->actuator_ctrllimited[a];
  s->lo = m->actuator_ctrlrange[2*a];
  s->hi = m->actuator_ctrlrange[2*a+1];

  /* numeric parameters: required ones, defaults from the Python tables */
  for (int k = 0; k < MTG_NNUMERIC; k++) {
    const char* text = mtg_envs_config(m, instance, MTG_NUMERIC[k].key);
    mjtNum x = MTG_NUMERIC[k].fallback;
    if (!text && MTG_NUMERIC[k].required)
      FAIL("actuator %s: config \"%s\" is missing (%s)", name, MTG_NUMERIC[k].key,
           MTG_NUMERIC[k].doc);
    if (text && mtg_envs_parse_number(text, &x))
      FAIL("actuator %s: config \"%s\" must be a finite number, got \"%s\"", name,
           MTG_NUMERIC[k].key, text);
    if (MTG_NUMERIC[k].index >= 0) s->p[MTG_NUMERIC[k].index] = x;
    else if (!strcmp(MTG_NUMERIC[k].key, "tau_act")) s->tau_act = x;
    else if (!strcmp(MTG_NUMERIC[k].key, "tau_deact")) s->tau_deact = x;
  }
  if (!(s->p[MTG_P_TAU0] > 0 && s->p[MTG_P_QDOT_MAX] > 0))
    FAIL("actuator %s: tau0 and qdot_max must be positive", name);
  if (!(s->p[MTG_P_P] < 0 && s->p[MTG_P_K] > 0))
    FAIL("actuator %s: fA must be a concave parabola (p < 0, k > 0)", name);
  if (!(s->tau_act > 0 && s->tau_deact > 0))
    FAIL("actuator %s: tau_act and tau_deact must be positive (s)", name);
  if (!(s->p[MTG_P_EPS0] > 0))
    FAIL("actuator %s: eps0 must be positive (rad)", name);

  const char* sign = mtg_envs_config(m, instance, "flexion_sign");
  mjtNum flexion = 1;
  if (sign && (mtg_envs_parse_number(sign, &flexion) || (flexion != 1 && flexion != -1)))
    FAIL("actuator %s: flexion_sign must be 1 or -1 (theta = flexion_sign * q), got \"%s\"",
         name, sign);
  s->p[MTG_P_FLEXION_SIGN] = flexion;

  const char* direction = mtg_envs_config(m, instance, "direction");
  if (!direction || (strcmp(direction, "flexor") && strcmp(direction, "extensor")))
    FAIL("actuator %s: config \"direction\" must be \"flexor\" or \"extensor\", got \"%s\"",
         name, direction ? direction : "");
  s->p[MTG_P_DIRECTION] = strcmp(direction, "flexor") ? -1 : 1;

  /* the passive element is there when its slack angle l0 is given */
  s->p[MTG_P_HAS_PE] = mtg_envs_config(m, instance, "l0") ? 1 : 0;

  const char* smooth = mtg_envs_config(m, instance, "smooth_fv");
  if (smooth && strcmp(smooth, "true") && strcmp(smooth, "false"))
    FAIL("actuator %s: smooth_fv must be \"true\" or \"false\", got \"%s\"", name, smooth);
  s->smooth = smooth && !strcmp(smooth, "true");

  /* the damper of the implicit velocity treatment */
  s->damper = mtg_envs_damper(m, instance, a, err, nerr);
  return s->damper == -2;
}

/* --- callbacks ------------------------------------------------------------------------ */

MTG_ENVS_CALLBACKS(mtg_instance, configure)

static mjtNum excitation(const mtg_instance* s, const mjData* d) {
  mjtNum u = d->ctrl[s->ctrl];
  if (s->limited) u = u < s->lo ? s->lo : (u > s->hi ? s->hi : u);
  return u;
}

static void act_dot(const mjModel* m, mjData* d, int instance) {
  const mtg_instance* s = (const mtg_instance*) d->plugin_data[instance];
  if (s->act < 0) return;
  casadi_real u = excitation(s, d), a = d->act[s->act], rate;
  casadi_real t_act = s->tau_act, t_deact = s->tau_deact;
  const casadi_real* arg[MTG_SZ_ARG] = {&u, &a, &t_act, &t_deact};
  casadi_real* res[MTG_SZ_RES] = {&rate};
  casadi_int iw[MTG_SZ_IW];
  casadi_real w[MTG_SZ_W];
  mtg_activation_rate(arg, res, iw, w, 0);
  d->act_dot[s->act] = rate;
}

static void compute(const mjModel* m, mjData* d, int instance, int capability_bit) {
  const mtg_instance* s = (const mtg_instance*) d->plugin_data[instance];
  casadi_real q = d->qpos[s->qpos], qdot = d->qvel[s->dof];
  casadi_real a = s->act >= 0 ? d->act[s->act] : excitation(s, d);
  casadi_real tau, slope;
  const casadi_real* arg[MTG_SZ_ARG] = {&q, &qdot, &a, s->p};
  casadi_real* res[MTG_SZ_RES] = {&tau, &slope};
  casadi_int iw[MTG_SZ_IW];
  casadi_real w[MTG_SZ_W];
  (s->smooth ? mtg_torque_smooth : mtg_torque)(arg, res, iw, w, 0);
  mjtNum* force = d->actuator_force;
  if (s->damper < 0) {
    force[m->actuator_outadr[s->actuator]] = tau;
    return;
  }
  force[m->actuator_outadr[s->actuator]] = tau - slope * qdot;
  d->ctrl[m->actuator_ctrladr[s->damper]] = -slope;
  force[m->actuator_outadr[s->damper]] = slope * qdot;  /* -ctrl * qdot */
}

mjPLUGIN_LIB_INIT(mtg_envs_mtg) {
  mjpPlugin plugin;
  mjp_defaultPlugin(&plugin);
  plugin.name = MTG_PLUGIN_NAME;
  plugin.capabilityflags |= mjPLUGIN_ACTUATOR;
  plugin.nattribute = MTG_NATTRIBUTE;
  plugin.attributes = MTG_ATTRIBUTES;
  mtg_envs_fill(&plugin);
  plugin.compute = compute;
  plugin.actuator_act_dot = act_dot;
  mjp_registerPlugin(&plugin);
}
