/* Helpers shared by the mtg_envs MuJoCo plugins: config parsing, the damper of the
   implicit velocity treatment, and the init/destroy/copy bookkeeping. */

#include <errno.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "plugin_common.h"

_Thread_local char mtg_envs_last_error[1024];

const char* mtg_envs_plugin_last_error(void) { return mtg_envs_last_error; }

const char* mtg_envs_config(const mjModel* m, int instance, const char* key) {
  const char* value = mj_getPluginConfig(m, instance, key);
  return (value && value[0]) ? value : NULL;
}

int mtg_envs_parse_number(const char* text, mjtNum* out) {
  char* end;
  errno = 0;
  double x = strtod(text, &end);
  while (*end == ' ') end++;
  if (end == text || *end || errno || !isfinite(x)) return 1;
  *out = x;
  return 0;
}

int mtg_envs_own_actuator(const mjModel* m, int instance, char* err, int nerr) {
  int own = -1;
  for (int i = 0; i < m->nactuator; i++) {
    if (m->actuator_plugin[i] != instance) continue;
    if (own >= 0) {
      snprintf(err, nerr, "plugin instance %d drives two actuators; give each actuator its "
               "own <plugin> element", instance);
      return -1;
    }
    own = i;
  }
  if (own < 0) snprintf(err, nerr, "plugin instance %d drives no actuator", instance);
  return own;
}

/* the damper name of plugin actuator a: its config, else "<name>_damper" */
static void damper_name(const mjModel* m, int a, char* out, int nout) {
  const char* given = mtg_envs_config(m, m->actuator_plugin[a], "damper");
  const char* name = mj_id2name(m, mjOBJ_ACTUATOR, a);
  if (given) snprintf(out, nout, "%s", given);
  else snprintf(out, nout, "%s_damper", name ? name : "");
}

int mtg_envs_damper(const mjModel* m, int instance, int a, char* err, int nerr) {
  const char* name = mj_id2name(m, mjOBJ_ACTUATOR, a);
  char damper[512], other[512];
  damper_name(m, a, damper, sizeof damper);
  if (!strcmp(damper, "none")) return -1;
  int d = mj_name2id(m, mjOBJ_ACTUATOR, damper);
  if (d < 0) {
    snprintf(err, nerr, "actuator %s: no damper actuator \"%s\"; add <general name=\"%s\" "
             "gaintype=\"affine\" gainprm=\"0 0 -1\" ctrllimited=\"false\"/> with the same "
             "transmission and gear for the implicit velocity treatment, or config "
             "damper=\"none\" (explicit: unstable at millisecond steps with stiff forces)",
             name, damper, damper);
    return -2;
  }
  const mjtNum* g = m->actuator_gainprm + mjNGAIN*d;
  int same = m->actuator_trntype[d] == m->actuator_trntype[a]
             && m->actuator_trnid[2*d] == m->actuator_trnid[2*a]
             && m->actuator_trnid[2*d+1] == m->actuator_trnid[2*a+1];
  for (int k = 0; k < 6; k++)
    same = same && m->actuator_gear[6*m->actuator_outadr[d]+k]
                   == m->actuator_gear[6*m->actuator_outadr[a]+k];
  if (!same || m->actuator_plugin[d] >= 0 || m->actuator_gaintype[d] != mjGAIN_AFFINE
      || g[0] != 0 || g[1] != 0 || g[2] != -1 || m->actuator_biastype[d] != mjBIAS_NONE
      || m->actuator_dyntype[d] != mjDYN_NONE || m->actuator_ctrllimited[d]
      || m->actuator_forcelimited[d]) {
    snprintf(err, nerr, "actuator %s: its damper \"%s\" must be <general gaintype=\"affine\" "
             "gainprm=\"0 0 -1\" ctrllimited=\"false\"/> with the same transmission and gear "
             "(force -ctrl * velocity)", name, damper);
    return -2;
  }
  for (int i = 0; i < m->nactuator; i++) {
    if (i == a || m->actuator_plugin[i] < 0) continue;
    damper_name(m, i, other, sizeof other);
    if (!strcmp(other, damper)) {
      snprintf(err, nerr, "actuator %s: damper \"%s\" is also actuator %s's; each needs its "
               "own", name, damper, mj_id2name(m, mjOBJ_ACTUATOR, i));
      return -2;
    }
  }
  if (m->opt.integrator != mjINT_IMPLICIT && m->opt.integrator != mjINT_IMPLICITFAST) {
    snprintf(err, nerr, "actuator %s: the damper's implicit velocity treatment needs "
             "<option integrator=\"implicitfast\"/> (or \"implicit\"); with another "
             "integrator set config damper=\"none\"", name);
    return -2;
  }
  return d;
}

int mtg_envs_init(const mjModel* m, mjData* d, int instance, size_t size,
                  int (*configure)(const mjModel*, int, void*, char*, int)) {
  void* s = calloc(1, size);
  char err[1024];
  if (!s) {
    mju_warning("mtg_envs: out of memory");
    return -1;
  }
  if (configure(m, instance, s, err, sizeof err)) {
    snprintf(mtg_envs_last_error, sizeof mtg_envs_last_error, "%s", err);
    mju_warning("mtg_envs: %s", err);
    free(s);
    return -1;
  }
  d->plugin_data[instance] = (uintptr_t) s;
  return 0;
}

void mtg_envs_destroy(mjData* d, int instance) {
  free((void*) d->plugin_data[instance]);
  d->plugin_data[instance] = 0;
}

void mtg_envs_copy(mjData* dest, const mjData* src, int instance, size_t size) {
  void* s = malloc(size);
  if (!s) {
    mju_error("mtg_envs: out of memory copying mjData");
    return;
  }
  memcpy(s, (const void*) src->plugin_data[instance], size);
  dest->plugin_data[instance] = (uintptr_t) s;
}
