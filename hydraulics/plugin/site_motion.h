// The vertical (world z) motion of a site, as MuJoCo computes it, without the rows the
// plugins do not read.
//
// MuJoCo keeps the motion about each kinematic tree's centre of mass: body b's spatial
// velocity cvel = [w; v_c] and each dof's axis cdof = [angular; linear] are taken at
// c = subtree_com[body_rootid[b]], so a point p on b moves at v_c + w x (p - c), whose z
// component is v_c,z + (w_x o_y - w_y o_x) with o = p - c. The functions below evaluate only
// that component, with the same operations as MuJoCo 4.0.1 (the pinned version: the z entry
// of mj_jacSite's translational Jacobian and of mj_objectVelocity's world-frame linear
// velocity, read from its library's code: no FMA, the cross product's terms in this order),
// so each value is the same double as MuJoCo's (tests/test_suspension.py checks the
// suspension's force and sensor against mj_jacSite and mj_objectVelocity bit for bit). The
// suspension and the NLC's load rate read only z, where the full functions computed every
// row (mj_jacSite also zeroing 3 nv entries of stack per call).

#ifndef ROADSIM_HYDRAULICS_PLUGIN_SITE_MOTION_H_
#define ROADSIM_HYDRAULICS_PLUGIN_SITE_MOTION_H_

#include <mujoco/mujoco.h>

namespace roadsim::hydraulics {

// d z_site / d qvel_i for each dof i of the chain that moves the site, in the chain's order
// from its last dof to the root: calls visit(i, value). The other dofs' entries are zero.
// (mj_jacSite(m, d, jacp, NULL, site): jacp[2 nv + i].)
template <class Visit>
void ForEachVerticalJacobianEntry(const mjModel* m, const mjData* d, int site, Visit visit) {
  const int body = m->site_bodyid[site];
  const mjtNum* p = d->site_xpos + 3 * site;
  const mjtNum* c = d->subtree_com + 3 * m->body_rootid[body];
  const double o_x = p[0] - c[0], o_y = p[1] - c[1];
  const int weld = m->body_weldid[body];  // the nearest ancestor-or-self with joints or mocap, else the world
  if (m->body_dofnum[weld] == 0) return;
  for (int i = m->body_dofadr[weld] + m->body_dofnum[weld] - 1; i >= 0; i = m->dof_parentid[i]) {
    const mjtNum* axis = d->cdof + 6 * i;
    visit(i, axis[5] + (axis[0] * o_y - axis[1] * o_x));
  }
}

// The site's vertical velocity [m/s] in the world frame (mj_objectVelocity(m, d, mjOBJ_SITE,
// site, res, 0): res[5]); zero where its weld root has no dofs (static or mocap).
inline double SiteVerticalVelocity(const mjModel* m, const mjData* d, int site) {
  const int body = m->site_bodyid[site];
  if (m->body_dofnum[m->body_weldid[body]] == 0) return 0;
  const mjtNum* v = d->cvel + 6 * body;
  const mjtNum* p = d->site_xpos + 3 * site;
  const mjtNum* c = d->subtree_com + 3 * m->body_rootid[body];
  const double o_x = p[0] - c[0], o_y = p[1] - c[1];
  return v[5] - (o_x * v[1] - o_y * v[0]);
}

}  // namespace roadsim::hydraulics

#endif  // ROADSIM_HYDRAULICS_PLUGIN_SITE_MOTION_H_
