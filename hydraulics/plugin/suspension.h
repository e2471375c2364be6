// roadsim.suspension: a nonlinear spring-damper between two sites as a MuJoCo passive
// plugin (the air springs and shock absorbers of thesis Eq 5.3).
//
// The element acts along the world z axis between a site on the upper body (body_site)
// and one on the lower body (axle_site). Its compression is
//   delta = (z_axle - z_body) - reference,
// positive when the two sites approach, zero when z_body - z_axle = -reference, and its
// compression rate is d(delta)/dt. The force, compressive-positive,
//   F = spring(delta) + damper(d delta/dt),
// is interpolated linearly in the two tables (and extrapolated linearly beyond them) and
// pushes the body up and the axle down. It is added to qfrc_passive every substep.
//
// Config attributes and the sensor's 3 values (delta [m], d delta/dt [m/s], F [N]) are the
// tables of suspension_schema.h.
// The plugin keeps no state.

#ifndef ROADSIM_HYDRAULICS_PLUGIN_SUSPENSION_H_
#define ROADSIM_HYDRAULICS_PLUGIN_SUSPENSION_H_

#include <memory>
#include <string>
#include <vector>

#include <mujoco/mujoco.h>

namespace roadsim::hydraulics {

// Piecewise-linear table y(x) with linear extrapolation from the end segments.
struct Table {
  std::vector<double> x, y;
  double operator()(double v) const;
};

class Suspension {
 public:
  static std::unique_ptr<Suspension> Create(const mjModel* m, int instance);
  static void RegisterPlugin();

  void Compute(const mjModel* m, mjData* d, int instance) const;  // adds to qfrc_passive
  void Sense(const mjModel* m, mjData* d, int instance) const;    // writes the sensors

 private:
  Suspension(int body_site, int axle_site, double reference, Table spring, Table damper,
             std::vector<int> sensor_adr);
  double Compression(const mjData* d) const;  // delta [m]

  int body_site_, axle_site_;
  double reference_;  // (z_axle - z_body) at zero compression [m]
  Table spring_, damper_;
  std::vector<int> sensor_adr_;
};

}  // namespace roadsim::hydraulics

#endif  // ROADSIM_HYDRAULICS_PLUGIN_SUSPENSION_H_
