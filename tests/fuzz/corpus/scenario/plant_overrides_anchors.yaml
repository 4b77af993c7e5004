# plant_overrides (errors name this file), a description, and anchors and aliases the scan must not expand.
name: plant_overrides_anchors
description: a short seek with an overridden input limit
plant: ../plants/skeleton_double_integrator.yaml
plant_overrides: { input_limit: 0.4, last_track: &stroke 50000 }
controller: ../controllers/pd_lead_skeleton.yaml
refgen: { profile: min_jerk, max_acceleration: 5.0e7, acceleration_constant: 3.7449e9 }
duration_s: 0.2
initial_position: 100
seeks: [ { at_s: 0.05, target: 300 }, { at_s: 0.1, target: *stroke } ]
