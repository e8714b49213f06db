/* porpoise.fiala: the tyres of one vehicle of porpoise's MuJoCo model (Mode.FIALA).
 *
 * A passive-force and sensor plugin attached to the vehicle's chassis body. At every force
 * evaluation (each stage of RK4) it computes, per axle i (front, rear), from the state alone:
 *
 *   geometry   P_i, n_i, t_i: the contact point on the road and the road normal / tangent
 *              there, from the mocap body <prefix><side>_contact (frame z = n, x = t), set
 *              each step by porpoise from the exact road (rigid-disc envelope);
 *              W_i: the wheel centre site <prefix><side>_wheel_centre;
 *   deflection d = d_static + R - n.(W - P)   [m], d_static = F_static / k;
 *              d' = n.v_P - n.v_W, n.v_P from userdata (the contact point's normal velocity,
 *              which MuJoCo cannot see on a mocap body);
 *   normal     F_z = k d + c d' while d > 0, never negative (touch_only = 1, the Fiala tyre
 *              of MSC.Adams); touch_only = 0: F_z = max(0, k d + c d') (porpoise's rig law,
 *              which can push while the tyre is off the road on a fast landing);
 *   slip       V_x = t.v_W, V_sx = t.(v_W - r w x n), r = n.(W - P) the loaded radius,
 *              w the wheel's angular velocity; the slip kappa is a state (the activation of
 *              the actuator <prefix>slip, integrated with the rest in every RK4 stage) that
 *              follows the slip ratio with the relaxation length sigma [m] (Pacejka's transient
 *              slip, as MSC.Adams' transient Fiala and Project Chrono's):
 *              sigma kappa' = -V_sx - |V_x| kappa, i.e. kappa -> -V_sx / |V_x| within
 *              sigma / |V_x| s; at standstill kappa integrates the slip distance (a tread
 *              spring) instead of dividing by a vanishing speed, so the law stays smooth and
 *              stable at low speed and with light wheels. The tread's damping c_t adds
 *              c_t sigma kappa' to the force (the slip used below is kappa + (c_t / C) sigma
 *              kappa'): without it the wheel's spin against the tread spring is a lightly
 *              damped oscillator at low speed (damping ratio |V_x| / (2 sigma w0), 0.015 at
 *              1 m/s), which every landing rings; c_t (attribute tread_c_<side>) makes it
 *              critically damped at standstill;
 *   long.      Fiala: mu = mu_s - (mu_s - mu_k) min(|kappa|, 1), kappa_c = mu F_z / (2 C);
 *              F_x = C kappa for |kappa| <= kappa_c, else sign(kappa) (mu F_z -
 *              (mu F_z)^2 / (4 |kappa| C)); 0 while F_z = 0 (airborne: spin kept);
 *   rolling    M_y = -f_rr F_z r tanh(w_y / w_eps) about the wheel axis;
 *
 * and applies F_z n + F_x t at the contact point r below the wheel centre, and M_y, to the
 * wheel body. Drive: with drive = 1, 2, 3 (front, rear, both) a PI speed controller on the
 * travel (x), F_d = kp (V - x') + ki (x_target - x) with V the drive actuator's ctrl and
 * x_target its activation (integrated with the state), applies torque share_i F_d R_i to
 * each driven wheel, at most mu_s F_static,i R_i, and the reaction to the chassis; drive = 0 leaves the travel to the
 * native servo. Drawbar: a horizontal force -P at height h_d above the static road level,
 * on the chassis. Sensor (dimension 11): F_z front/rear [N], F_x front/rear [N], kappa
 * front/rear [1], wheel torque front/rear [N m], F_d [N], M_y front/rear [N m]. The
 * instance is attached to the chassis (passive forces), to the actuator <prefix>slip
 * (actdim 2: the slip states; it applies no force) and to the sensor <prefix>tyres.
 *
 * Units: SI throughout. Written for porpoise (models/tyre/fiala.py builds and loads it).
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <mujoco/mujoco.h>

#define NSENSOR 11

static const char* kAttr[] = {
  "prefix", "userdata_adr", "touch_only", "drive", "w_eps",
  "k_front", "c_front", "load_front", "radius_front", "slip_front", "mu_s_front", "mu_k_front",
  "rr_front", "share_front", "relax_front", "tread_c_front",
  "k_rear", "c_rear", "load_rear", "radius_rear", "slip_rear", "mu_s_rear", "mu_k_rear",
  "rr_rear", "share_rear", "relax_rear", "tread_c_rear",
  "kp", "ki", "drawbar_n", "drawbar_height_m", "cg_height_m", "rear_distance_m",
};
#define NATTR ((int)(sizeof(kAttr) / sizeof(kAttr[0])))

typedef struct {
  double k, c, load, radius, slip, mu_s, mu_k, rr, share, relax, tread_c;
  int contact_mocap, centre_site, wheel_body;
} Axle;

typedef struct {
  Axle axle[2];
  int userdata_adr, touch_only, drive;
  double w_eps, kp, ki, drawbar_n, drawbar_height_m, cg_height_m, rear_distance_m;
  int chassis_body, drive_joint, drive_actuator, sensor_adr, slip_actuator, slip_act;
  const mjModel* model;  /* the model these parameters were read from */
  /* The slip law's inputs from the last passive-force evaluation, per axle: V_sx and |V_x|
   * (functions of position and velocity only). MuJoCo evaluates the passive forces before
   * the activation rates in every forward pass (and skips both stages together), so the
   * rates reuse them: kappa' = -(V_sx + |V_x| kappa) / sigma with kappa read now, the same
   * arithmetic as a fresh evaluation (a tenth of the step cost saved). */
  double slip_vsx[2], slip_vx_abs[2];
  int slip_valid;
} Vehicle;

static double attr(const mjModel* m, int instance, const char* name, int* ok) {
  const char* v = mj_getPluginConfig(m, instance, name);
  if (!v || !v[0]) {
    mju_warning("porpoise.fiala: missing attribute %s", name);
    *ok = 0;
    return 0.0;
  }
  return strtod(v, NULL);
}

static int named(const mjModel* m, int type, const char* prefix, const char* name, int* ok) {
  char full[256];
  snprintf(full, sizeof(full), "%s%s", prefix, name);
  int id = mj_name2id(m, type, full);
  if (id < 0) {
    mju_warning("porpoise.fiala: no element named %s", full);
    *ok = 0;
  }
  return id;
}

static int nstate(const mjModel* m, int instance) { return 0; }

static int nsensordata(const mjModel* m, int instance, int sensor_id) { return NSENSOR; }

/* Read the instance's parameters and element ids from the model into v; 1 if all is well.
 * Called at init and again whenever the data is stepped with another model: MuJoCo's
 * rollout steps one mjData per thread with any of the models it was given (models of the
 * same structure, e.g. other vehicles), and the parameters must be that model's. */
static int configure(const mjModel* m, int instance, Vehicle* v) {
  int ok = 1;
  v->model = m;
  v->slip_valid = 0;
  const char* prefix = mj_getPluginConfig(m, instance, "prefix");
  if (!prefix) prefix = "";
  v->userdata_adr = (int)attr(m, instance, "userdata_adr", &ok);
  v->touch_only = (int)attr(m, instance, "touch_only", &ok);
  v->drive = (int)attr(m, instance, "drive", &ok);
  v->w_eps = attr(m, instance, "w_eps", &ok);
  v->kp = attr(m, instance, "kp", &ok);
  v->ki = attr(m, instance, "ki", &ok);
  v->drawbar_n = attr(m, instance, "drawbar_n", &ok);
  v->drawbar_height_m = attr(m, instance, "drawbar_height_m", &ok);
  v->cg_height_m = attr(m, instance, "cg_height_m", &ok);
  v->rear_distance_m = attr(m, instance, "rear_distance_m", &ok);
  const char* side[2] = {"front", "rear"};
  for (int i = 0; i < 2; i++) {
    char key[64];
    Axle* a = &v->axle[i];
#define ATTR(field, stem)                                   \
    snprintf(key, sizeof(key), "%s_%s", stem, side[i]);     \
    a->field = attr(m, instance, key, &ok);
    ATTR(k, "k") ATTR(c, "c") ATTR(load, "load") ATTR(radius, "radius") ATTR(slip, "slip")
    ATTR(mu_s, "mu_s") ATTR(mu_k, "mu_k") ATTR(rr, "rr") ATTR(share, "share")
    ATTR(relax, "relax") ATTR(tread_c, "tread_c")
#undef ATTR
    char name[64];
    snprintf(name, sizeof(name), "%s_contact", side[i]);
    int body = named(m, mjOBJ_BODY, prefix, name, &ok);
    a->contact_mocap = body >= 0 ? m->body_mocapid[body] : -1;
    if (body >= 0 && a->contact_mocap < 0) {
      mju_warning("porpoise.fiala: body %s%s is not a mocap body", prefix, name);
      ok = 0;
    }
    snprintf(name, sizeof(name), "%s_wheel_centre", side[i]);
    a->centre_site = named(m, mjOBJ_SITE, prefix, name, &ok);
    snprintf(name, sizeof(name), "%s_wheel", side[i]);
    a->wheel_body = named(m, mjOBJ_BODY, prefix, name, &ok);
  }
  v->chassis_body = named(m, mjOBJ_BODY, prefix, "chassis", &ok);
  v->drive_joint = named(m, mjOBJ_JOINT, prefix, "drive", &ok);
  v->drive_actuator = named(m, mjOBJ_ACTUATOR, prefix, "drive", &ok);
  v->sensor_adr = -1;
  for (int s = 0; s < m->nsensor; s++) {
    if (m->sensor_type[s] == mjSENS_PLUGIN && m->sensor_plugin[s] == instance) {
      v->sensor_adr = m->sensor_adr[s];
    }
  }
  v->slip_actuator = -1;
  for (int u = 0; u < m->nu; u++) {
    if (m->actuator_plugin[u] == instance) v->slip_actuator = u;
  }
  if (v->slip_actuator < 0 || m->actuator_actnum[v->slip_actuator] < 2) {
    mju_warning("porpoise.fiala: needs its actuator (the slip states) with actdim = 2");
    ok = 0;
  } else {
    v->slip_act = m->actuator_actadr[v->slip_actuator];
  }
  if (ok && v->userdata_adr + 2 > m->nuserdata) {
    mju_warning("porpoise.fiala: userdata_adr %d needs nuserdata >= %d", v->userdata_adr,
                v->userdata_adr + 2);
    ok = 0;
  }
  return ok;
}

static int init(const mjModel* m, mjData* d, int instance) {
  Vehicle* v = (Vehicle*)calloc(1, sizeof(Vehicle));
  if (!v) return -1;
  if (!configure(m, instance, v)) {
    free(v);
    return -1;
  }
  d->plugin_data[instance] = (uintptr_t)v;
  return 0;
}

static void destroy(mjData* d, int instance) {
  free((void*)d->plugin_data[instance]);
  d->plugin_data[instance] = 0;
}

static void reset(const mjModel* m, mjtNum* plugin_state, void* plugin_data, int instance) {
  if (plugin_data) ((Vehicle*)plugin_data)->slip_valid = 0;
}

/* The tyre of axle i: forces, the slip state's rate and what the sensor reports. */
typedef struct {
  double fz, fx, kappa, kappa_dot, my, torque, point[3], n[3], t[3], vsx, vx_abs;
} Tyre;

static double fiala_fx(const Axle* a, double kappa, double fz) {
  if (fz <= 0.0) return 0.0;
  double s = fabs(kappa) < 1.0 ? fabs(kappa) : 1.0;
  double mu = a->mu_s - (a->mu_s - a->mu_k) * s;
  double crit = mu * fz / (2.0 * a->slip);
  if (fabs(kappa) <= crit) return a->slip * kappa;
  double f1 = mu * fz;
  double f2 = f1 * f1 / (4.0 * fabs(kappa) * a->slip);
  return (kappa > 0 ? 1.0 : -1.0) * (f1 - f2);
}

static void tyre(const mjModel* m, const mjData* d, const Vehicle* v, int i, Tyre* out) {
  const Axle* a = &v->axle[i];
  const mjtNum* P = d->mocap_pos + 3 * a->contact_mocap;
  mjtNum rot[9];
  mju_quat2Mat(rot, d->mocap_quat + 4 * a->contact_mocap);
  for (int j = 0; j < 3; j++) {
    out->t[j] = rot[3 * j + 0];  /* frame x axis: the road tangent */
    out->n[j] = rot[3 * j + 2];  /* frame z axis: the road normal */
  }
  const mjtNum* W = d->site_xpos + 3 * a->centre_site;
  mjtNum rel[3] = {W[0] - P[0], W[1] - P[1], W[2] - P[2]};
  double r = mju_dot3(out->n, rel);  /* loaded radius: wheel centre above the contact */
  double defl = a->load / a->k + a->radius - r;
  mjtNum vel[6];
  mj_objectVelocity(m, d, mjOBJ_SITE, a->centre_site, vel, 0);  /* [angular, linear] */
  const mjtNum* vw = vel + 3;
  mjtNum wvel[6];
  mj_objectVelocity(m, d, mjOBJ_BODY, a->wheel_body, wvel, 0);
  const mjtNum* w = wvel;
  double rate = d->userdata[v->userdata_adr + i] - mju_dot3(out->n, vw);
  double fz = a->k * defl + a->c * rate;
  if (v->touch_only && defl <= 0.0) fz = 0.0;
  if (fz < 0.0) fz = 0.0;
  /* Contact point velocity: v_W + w x (-r_e n), r_e the rolling radius: the loaded radius,
   * at most the free radius R + F_static / k (in the air the wheel rolls on nothing: the slip
   * then relaxes towards what a free wheel of that radius would show, not towards a slip of
   * the gap). */
  double free_radius = a->radius + a->load / a->k;
  double re = r < free_radius ? r : free_radius;
  mjtNum wxn[3];
  mju_cross(wxn, w, out->n);
  double vx = mju_dot3(out->t, vw);
  double vsx = vx - re * mju_dot3(out->t, wxn);
  out->kappa = d->act[v->slip_act + i];
  out->vsx = vsx;
  out->vx_abs = fabs(vx);
  out->kappa_dot = -(out->vsx + out->vx_abs * out->kappa) / a->relax;
  out->fz = fz;
  double damped = out->kappa + a->tread_c / a->slip * a->relax * out->kappa_dot;
  out->fx = fiala_fx(a, damped, fz);
  out->my = -a->rr * fz * re * tanh(w[1] / v->w_eps);
  for (int j = 0; j < 3; j++) out->point[j] = W[j] - re * out->n[j];
  out->torque = 0.0;
}

/* qfrc += J(point, body)' force + Jr(body)' torque, over the dofs that move the body only.
 * mj_applyFT does the same with dense Jacobians of length nv, which makes a model of N
 * vehicles cost O(N) per tyre (O(N^2) per step): 16 vehicles per model stepped at half
 * the speed. The columns are MuJoCo's own (mj_jac): jacp_j = cdof_lin + cdof_ang x (p - c),
 * jacr_j = cdof_ang, with c the centre of mass of the body's root subtree, so
 * J' F = cdof_lin . F + cdof_ang . ((p - c) x F + torque). */
static void apply_ft(const mjModel* m, mjData* d, const mjtNum force[3],
                     const mjtNum torque[3], const mjtNum point[3], int body, mjtNum* qfrc) {
  const mjtNum* c = d->subtree_com + 3 * m->body_rootid[body];
  mjtNum off[3] = {point[0] - c[0], point[1] - c[1], point[2] - c[2]}, moment[3];
  mju_cross(moment, off, force);
  for (int k = 0; k < 3; k++) moment[k] += torque[k];
  while (body > 0 && m->body_dofnum[body] == 0) body = m->body_parentid[body];
  if (body <= 0) return;
  for (int j = m->body_dofadr[body] + m->body_dofnum[body] - 1; j >= 0; j = m->dof_parentid[j]) {
    const mjtNum* cdof = d->cdof + 6 * j;
    qfrc[j] += mju_dot3(cdof, moment) + mju_dot3(cdof + 3, force);
  }
}

static double drive_force(const mjModel* m, const mjData* d, const Vehicle* v) {
  int jq = m->jnt_qposadr[v->drive_joint], jv = m->jnt_dofadr[v->drive_joint];
  int act = m->actuator_actadr[v->drive_actuator];
  double speed = d->ctrl[v->drive_actuator];
  return v->kp * (speed - d->qvel[jv]) + v->ki * (d->act[act] - d->qpos[jq]);
}

/* The instance's parameters for model m (re-read if the data was last used with another). */
static Vehicle* vehicle_for(const mjModel* m, mjData* d, int instance) {
  Vehicle* v = (Vehicle*)d->plugin_data[instance];
  if (v->model != m && !configure(m, instance, v)) {
    mju_error("porpoise.fiala: instance %d of another model does not fit this data", instance);
  }
  return v;
}

static void compute(const mjModel* m, mjData* d, int instance, int capability_bit) {
  Vehicle* v = vehicle_for(m, d, instance);
  if (capability_bit == mjPLUGIN_ACTUATOR) {
    d->actuator_force[v->slip_actuator] = 0.0;  /* a state holder: no force of its own */
    return;
  }
  if (capability_bit != mjPLUGIN_PASSIVE && capability_bit != mjPLUGIN_SENSOR) return;
  Tyre ty[2];
  double fd = v->drive ? drive_force(m, d, v) : 0.0;
  for (int i = 0; i < 2; i++) {
    tyre(m, d, v, i, &ty[i]);
    if (v->drive & (1 << i)) {
      /* The drivetrain delivers at most the axle's static traction, mu_s F_static R: an
       * engine sized to spin the wheels on a level road, not to throw the vehicle over. */
      const Axle* a = &v->axle[i];
      double limit = a->mu_s * a->load * a->radius;
      double torque = a->share * fd * a->radius;
      ty[i].torque = torque > limit ? limit : (torque < -limit ? -limit : torque);
    }
  }
  if (capability_bit == mjPLUGIN_SENSOR) {
    if (v->sensor_adr < 0) return;
    mjtNum* s = d->sensordata + v->sensor_adr;
    for (int i = 0; i < 2; i++) {
      s[0 + i] = ty[i].fz;
      s[2 + i] = ty[i].fx;
      s[4 + i] = ty[i].kappa;
      s[6 + i] = ty[i].torque;
      s[9 + i] = ty[i].my;
    }
    s[8] = fd;
    return;
  }
  for (int i = 0; i < 2; i++) {
    v->slip_vsx[i] = ty[i].vsx;
    v->slip_vx_abs[i] = ty[i].vx_abs;
  }
  v->slip_valid = 1;
  for (int i = 0; i < 2; i++) {
    const Axle* a = &v->axle[i];
    mjtNum force[3], torque[3] = {0.0, ty[i].my + ty[i].torque, 0.0};
    for (int j = 0; j < 3; j++) force[j] = ty[i].fz * ty[i].n[j] + ty[i].fx * ty[i].t[j];
    apply_ft(m, d, force, torque, ty[i].point, a->wheel_body, d->qfrc_passive);
    if (ty[i].torque != 0.0) {  /* the drive torque's reaction on the body */
      mjtNum zero[3] = {0.0, 0.0, 0.0}, back[3] = {0.0, -ty[i].torque, 0.0};
      apply_ft(m, d, zero, back, d->xpos + 3 * v->chassis_body, v->chassis_body,
                 d->qfrc_passive);
    }
  }
  if (v->drawbar_n != 0.0) {
    /* Horizontal pull backwards at the hitch: rear_distance_m behind the CG along the body,
     * drawbar_height_m above the static road level, i.e. (h_d - h) above the CG. */
    const mjtNum* x = d->xpos + 3 * v->chassis_body;
    const mjtNum* R = d->xmat + 9 * v->chassis_body;
    mjtNum local[3] = {-v->rear_distance_m, 0.0, v->drawbar_height_m - v->cg_height_m};
    mjtNum hitch[3];
    mju_mulMatVec3(hitch, R, local);
    for (int j = 0; j < 3; j++) hitch[j] += x[j];
    mjtNum pull[3] = {-v->drawbar_n, 0.0, 0.0}, zero[3] = {0.0, 0.0, 0.0};
    apply_ft(m, d, pull, zero, hitch, v->chassis_body, d->qfrc_passive);
  }
}

static void act_dot(const mjModel* m, mjData* d, int instance) {
  Vehicle* v = vehicle_for(m, d, instance);
  for (int i = 0; i < 2; i++) {
    if (v->slip_valid) {
      double kappa = d->act[v->slip_act + i];
      d->act_dot[v->slip_act + i] = -(v->slip_vsx[i] + v->slip_vx_abs[i] * kappa)
                                    / v->axle[i].relax;
    } else {
      Tyre ty;
      tyre(m, d, v, i, &ty);
      d->act_dot[v->slip_act + i] = ty.kappa_dot;
    }
  }
}

mjPLUGIN_LIB_INIT(porpoise_fiala) {
  mjpPlugin p;
  mjp_defaultPlugin(&p);
  p.name = "porpoise.fiala";
  p.capabilityflags |= mjPLUGIN_PASSIVE | mjPLUGIN_SENSOR | mjPLUGIN_ACTUATOR;
  p.needstage = mjSTAGE_VEL;
  p.nattribute = NATTR;
  p.attributes = kAttr;
  p.nstate = nstate;
  p.nsensordata = nsensordata;
  p.init = init;
  p.destroy = destroy;
  p.reset = reset;
  p.compute = compute;
  p.actuator_act_dot = act_dot;
  mjp_registerPlugin(&p);
}
