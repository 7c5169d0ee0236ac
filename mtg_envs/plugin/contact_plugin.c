/* mtg_envs.contact: the smooth sphere-half-space contact inside mj_step, as a MuJoCo
 * passive-force plugin that drives the model's contact actuators.
 *
 * It does in C what mtg_envs.contact.ContactActuation does from Python before every
 * mj_step, on the same MJCF: the spheres named by <text name="smooth_contact_spheres">,
 * each a sphere <site> (its size the radius), with four actuators through it relative to
 * a world-fixed refsite: <S>_contact_z (motor, gear "0 0 1 0 0 0"), <S>_contact_x
 * (motor, gear "1 0 0 0 -R 0": along x at the lowest point), and their dampers
 * <S>_contact_z_damper, <S>_contact_x_damper (<general gaintype="affine"
 * gainprm="0 0 -1">). The law's parameters are the model's
 * <numeric name="smooth_contact_<parameter>"> (defaults those of ContactParameters);
 * the floor is z = 0.
 *
 * MuJoCo calls passive plugins in mj_fwdVelocity, after the body velocities and before
 * the actuator forces: the plugin evaluates the law at the current state (contact_law,
 * CasADi's C of mtg_envs.contact.law through mtg_envs.plugin.functions), linearised in
 * each direction's own velocity, and writes the motors' ctrl (the intercepts F - s v)
 * and the dampers' ctrl (-s). The actuator forces then add up to the law's forces, and
 * implicitfast takes the dampers' velocity derivatives into its step. Declared once per
 * model: <extension><plugin plugin="mtg_envs.contact"><instance name="..."/></plugin>.
 * With contacts disabled (<flag contact="disable"/>) it writes zeros. */

#define _POSIX_C_SOURCE 200809L  /* strtok_r */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include <mujoco/mujoco.h>

#include "mtg_plugin_config.h"
#include "plugin_common.h"

#define MAX_SPHERES 64

typedef struct {
  int n;
  int site[MAX_SPHERES];
  mjtNum radius[MAX_SPHERES];
  int ctrl[MAX_SPHERES][4];  /* ctrl addresses: z motor, x motor, z damper, x damper */
  casadi_real p[CONTACT_NPARAM];
} contact_instance;

static const char* const SUFFIX[4] = {"_contact_z", "_contact_x", "_contact_z_damper",
                                      "_contact_x_damper"};

static int check_actuator(const mjModel* m, int a, int site, const mjtNum* gear, int damper,
                          char* err, int nerr) {
  const char* name = mj_id2name(m, mjOBJ_ACTUATOR, a);
  const mjtNum* g = m->actuator_gainprm + mjNGAIN*a;
  int ok = m->actuator_trntype[a] == mjTRN_SITE && m->actuator_trnid[2*a] == site
           && m->actuator_trnid[2*a+1] >= 0 && m->actuator_plugin[a] < 0
           && m->actuator_biastype[a] == mjBIAS_NONE && m->actuator_dyntype[a] == mjDYN_NONE
           && !m->actuator_ctrllimited[a] && !m->actuator_forcelimited[a]
           && m->actuator_gaintype[a] == (damper ? mjGAIN_AFFINE : mjGAIN_FIXED)
           && (damper ? (g[0] == 0 && g[1] == 0 && g[2] == -1) : g[0] == 1);
  for (int k = 0; k < 6; k++)
    ok = ok && fabs(m->actuator_gear[6*m->actuator_outadr[a]+k] - gear[k]) <= 1e-12;
  if (!ok)
    FAIL("contact actuator %s must act through site %s relative to a world-fixed refsite, "
         "gear \"%g %g %g %g %g %g\", ctrllimited=\"false\", as %s (see "
         "mtg_envs.contact.contact_actuators_mjcf)", name, mj_id2name(m, mjOBJ_SITE, site),
         gear[0], gear[1], gear[2], gear[3], gear[4], gear[5],
         damper ? "<general gaintype=\"affine\" gainprm=\"0 0 -1\">" : "a <motor>");
  return 0;
}

static int configure(const mjModel* m, int instance, void* state, char* err, int nerr) {
  contact_instance* s = (contact_instance*) state;
  int text = mj_name2id(m, mjOBJ_TEXT, "smooth_contact_spheres");
  if (text < 0)
    FAIL("the model declares no contact spheres: it needs <custom><text "
         "name=\"smooth_contact_spheres\" data=\"<sphere site names>\"/></custom>");
  if (m->opt.integrator != mjINT_IMPLICIT && m->opt.integrator != mjINT_IMPLICITFAST)
    FAIL("the smooth contact's implicit velocity treatment needs <option "
         "integrator=\"implicitfast\"/> (or \"implicit\")");
  char names[4096];
  snprintf(names, sizeof names, "%s", m->text_data + m->text_adr[text]);
  s->n = 0;
  /* strtok_r: MuJoCo may create the mjData of a batch (and call init) on several threads
     at once, and strtok's hidden state would be shared between them */
  char* rest = NULL;
  const char* sep = " \t\n";
  for (char* tok = strtok_r(names, sep, &rest); tok; tok = strtok_r(NULL, sep, &rest)) {
    if (s->n == MAX_SPHERES) FAIL("more than %d contact spheres", MAX_SPHERES);
    int site = mj_name2id(m, mjOBJ_SITE, tok);
    if (site < 0 || m->site_type[site] != mjGEOM_SPHERE)
      FAIL("contact sphere %s needs a <site name=\"%s\" type=\"sphere\" size=\"<radius>\">",
           tok, tok);
    mjtNum r = m->site_size[3*site];
    mjtNum gz[6] = {0, 0, 1, 0, 0, 0}, gx[6] = {1, 0, 0, 0, -r, 0};
    for (int k = 0; k < 4; k++) {
      char actuator[300];
      snprintf(actuator, sizeof actuator, "%s%s", tok, SUFFIX[k]);
      int a = mj_name2id(m, mjOBJ_ACTUATOR, actuator);
      if (a < 0) FAIL("contact sphere %s has no actuator %s", tok, actuator);
      if (check_actuator(m, a, site, k % 2 ? gx : gz, k >= 2, err, nerr)) return 1;
      s->ctrl[s->n][k] = m->actuator_ctrladr[a];
    }
    s->site[s->n] = site;
    s->radius[s->n] = r;
    s->n++;
  }
  if (!s->n) FAIL("<text name=\"smooth_contact_spheres\"> names no sphere");
  for (int k = 0; k < CONTACT_NPARAM; k++) {
    char key[128];
    snprintf(key, sizeof key, "smooth_contact_%s", CONTACT_PARAMS[k].key);
    int id = mj_name2id(m, mjOBJ_NUMERIC, key);
    mjtNum x = id >= 0 ? m->numeric_data[m->numeric_adr[id]] : CONTACT_PARAMS[k].fallback;
    if (!isfinite(x) || x < 0 || (x == 0 && CONTACT_PARAMS[k].positive))
      FAIL("<numeric name=\"%s\"> must be %s, got %g", key,
           CONTACT_PARAMS[k].positive ? "positive" : "non-negative", x);
    s->p[k] = x;
  }
  return 0;
}

MTG_ENVS_CALLBACKS(contact_instance, configure)

static void compute(const mjModel* m, mjData* d, int instance, int capability_bit) {
  const contact_instance* s = (const contact_instance*) d->plugin_data[instance];
  int off = m->opt.disableflags & mjDSBL_CONTACT;
  for (int i = 0; i < s->n; i++) {
    const int* c = s->ctrl[i];
    if (off) {
      d->ctrl[c[0]] = d->ctrl[c[1]] = d->ctrl[c[2]] = d->ctrl[c[3]] = 0;
      continue;
    }
    mjtNum vel[6];  /* the centre's [angular; linear] velocity, world frame */
    mj_objectVelocity(m, d, mjOBJ_SITE, s->site[i], vel, 0);
    /* of the lowest point, centre - R z: v + w x (-R z) */
    casadi_real h = d->site_xpos[3*s->site[i]+2], vx = vel[3] - s->radius[i] * vel[1];
    casadi_real vz = vel[5], r = s->radius[i], fx, fz, sx, sz;
    const casadi_real* arg[CONTACT_SZ_ARG] = {&h, &vx, &vz, &r, s->p};
    casadi_real* res[CONTACT_SZ_RES] = {&fx, &fz, &sx, &sz};
    casadi_int iw[CONTACT_SZ_IW];
    casadi_real w[CONTACT_SZ_W];
    contact_law(arg, res, iw, w, 0);
    d->ctrl[c[0]] = fz - sz * vz;
    d->ctrl[c[1]] = fx - sx * vx;
    d->ctrl[c[2]] = -sz;
    d->ctrl[c[3]] = -sx;
  }
}

mjPLUGIN_LIB_INIT(mtg_envs_contact) {
  mjpPlugin plugin;
  mjp_defaultPlugin(&plugin);
  plugin.name = CONTACT_PLUGIN_NAME;
  plugin.capabilityflags |= mjPLUGIN_PASSIVE;
  plugin.nattribute = 0;
  plugin.attributes = NULL;
  mtg_envs_fill(&plugin);
  plugin.compute = compute;
  mjp_registerPlugin(&plugin);
}
