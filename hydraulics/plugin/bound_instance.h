// A plugin instance object bound to the model it was built from.
//
// Our plugins read their config once (Config::FromModel) into an object kept in
// mjData.plugin_data. mujoco.batch.Batch.set_models steps each simulation's data, made
// with the batch's model, on a per-simulation model whose plugin attributes may differ (a
// randomized plant), so the object must follow the model it is called with: Get(m)
// rebuilds it with T::Create when m is not the model it was built from. A config that
// Create refuses (it warns) keeps the previous object.

#ifndef ROADSIM_HYDRAULICS_PLUGIN_BOUND_INSTANCE_H_
#define ROADSIM_HYDRAULICS_PLUGIN_BOUND_INSTANCE_H_

#include <memory>
#include <utility>

#include <mujoco/mujoco.h>

namespace roadsim::hydraulics {

// The stage the plugins' sensors (servo-actuator and suspension) are evaluated at
// (mjpPlugin.needstage; here, shared by both plugins' registration). Their values are
// functions of the position and velocity stages, the plugin state and ctrl, so at the
// acceleration stage they are the doubles the velocity stage gave unless mjcb_control changed
// ctrl in between (the valve current without inner loop reads it; the project sets no
// control callback). At the velocity stage MuJoCo ran mj_subtreeVel first for them (a
// measurable share of the four-poster's step, docs/plugin.md); at the acceleration stage it runs
// mj_rnePostConstraint, which the bus's accelerometers need anyway (a model without
// acceleration sensors, e.g. the single-actuator rig, pays about as much for it as for
// mj_subtreeVel). subtree_linvel and subtree_angmom are then left unset, as without plugins.
// The sensors are therefore written by mj_forward, mj_step2 or a batch's mjSTAGE_ACC, not by
// mj_step1 alone or a batch step's mjSTAGE_VEL (hydraulics/accessor.py).
inline constexpr int kSensorStage = mjSTAGE_ACC;

template <class T>
class BoundInstance {
 public:
  BoundInstance(const mjModel* m, std::unique_ptr<T> object)
      : source_(m), object_(std::move(object)) {}

  T* Get(const mjModel* m, int instance) {
    if (m != source_) {
      std::unique_ptr<T> fresh = T::Create(m, instance);
      if (fresh != nullptr) object_ = std::move(fresh);
      source_ = m;
    }
    return object_.get();
  }

  // init: a new bound object in d->plugin_data, or -1 if T::Create refuses the config.
  static int Init(const mjModel* m, mjData* d, int instance) {
    std::unique_ptr<T> object = T::Create(m, instance);
    if (object == nullptr) return -1;
    d->plugin_data[instance] = reinterpret_cast<uintptr_t>(new BoundInstance(m, std::move(object)));
    return 0;
  }
  static void Destroy(mjData* d, int instance) {
    delete reinterpret_cast<BoundInstance*>(d->plugin_data[instance]);
    d->plugin_data[instance] = 0;
  }
  static T* Of(const mjModel* m, uintptr_t plugin_data, int instance) {
    return reinterpret_cast<BoundInstance*>(plugin_data)->Get(m, instance);
  }

 private:
  const mjModel* source_;
  std::unique_ptr<T> object_;
};

}  // namespace roadsim::hydraulics

#endif  // ROADSIM_HYDRAULICS_PLUGIN_BOUND_INSTANCE_H_
