# The example plugin with pd_lead_skeleton.yaml's design: the same law as config/controllers/pd_lead_skeleton.yaml.
law: plugin
library: ../../build/examples/pd_lead_plugin/libpd_lead_plugin.so   # relative to this file
params:
  bandwidth_hz: 300
  damping: 0.8
  acceleration_constant: 3.7449e9
  derivative_filter_hz: 1500
