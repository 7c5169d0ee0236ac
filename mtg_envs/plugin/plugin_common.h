/* Helpers shared by the mtg_envs MuJoCo plugins (mtg_plugin.c, contact_plugin.c). */
#ifndef MTG_ENVS_PLUGIN_COMMON_H
#define MTG_ENVS_PLUGIN_COMMON_H

#include <mujoco/mujoco.h>

/* the last configuration error of this thread (MuJoCo reports only "init failed") */
extern _Thread_local char mtg_envs_last_error[1024];

/* a config attribute, NULL when absent or empty */
const char* mtg_envs_config(const mjModel* m, int instance, const char* key);

/* a finite number, the whole string; 0 on success */
int mtg_envs_parse_number(const char* text, mjtNum* out);

/* the one actuator driven by plugin instance `instance`, or -1 (err filled) */
int mtg_envs_own_actuator(const mjModel* m, int instance, char* err, int nerr);

/* The damper of actuator a (config "damper", default "<name>_damper"; "none": -1):
   same transmission and gear as a, <general gaintype="affine" gainprm="0 0 -1">, not
   shared with another plugin actuator, and an implicit integrator. Returns its id, -1
   for "none", -2 on error (err filled). */
int mtg_envs_damper(const mjModel* m, int instance, int a, char* err, int nerr);

/* init's common part: allocate `size` bytes, run configure, store or report */
int mtg_envs_init(const mjModel* m, mjData* d, int instance, size_t size,
                  int (*configure)(const mjModel*, int, void*, char*, int));
void mtg_envs_destroy(mjData* d, int instance);
void mtg_envs_copy(mjData* dest, const mjData* src, int instance, size_t size);

#define FAIL(...) do { snprintf(err, nerr, __VA_ARGS__); return 1; } while (0)

/* the stateless callbacks of a plugin whose per-mjData data is one `type`, filled by
   `configure(m, instance, data, err, nerr)` */
#define MTG_ENVS_CALLBACKS(type, configure)                                            \
  static int nstate(const mjModel* m, int instance) { return 0; }                       \
  static int init(const mjModel* m, mjData* d, int instance) {                          \
    return mtg_envs_init(m, d, instance, sizeof(type), configure);                       \
  }                                                                                       \
  static void copy(mjData* dest, const mjModel* m, const mjData* src, int instance) {    \
    mtg_envs_copy(dest, src, instance, sizeof(type));                                    \
  }                                                                                       \
  static void reset(const mjModel* m, mjtNum* state, void* data, int instance) {}       \
  static void mtg_envs_fill(mjpPlugin* p) {                                              \
    p->nstate = nstate;                                                                  \
    p->init = init;                                                                      \
    p->destroy = mtg_envs_destroy;                                                       \
    p->copy = copy;                                                                      \
    p->reset = reset;                                                                    \
  }

#endif
