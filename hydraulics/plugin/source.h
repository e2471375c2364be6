// Supply and return pressures seen at the servovalve ports.
//
// This stage is where the hydraulic power unit meets the valve. Here it holds the
// pump and tank pressures constant (the thesis's close-coupled assumption, Sec 4.1.1);
// the line-dynamics model (Sec 3.2, Fig 3.9) replaces it with states of its own.

#ifndef ROADSIM_HYDRAULICS_PLUGIN_SOURCE_H_
#define ROADSIM_HYDRAULICS_PLUGIN_SOURCE_H_

namespace roadsim::hydraulics {

struct ConstantSource {
  double supply_pressure;  // p_S [Pa]
  double return_pressure;  // p_R [Pa]

  void Pressures(double* p_s, double* p_r) const {
    *p_s = supply_pressure;
    *p_r = return_pressure;
  }
};

}  // namespace roadsim::hydraulics

#endif  // ROADSIM_HYDRAULICS_PLUGIN_SOURCE_H_
