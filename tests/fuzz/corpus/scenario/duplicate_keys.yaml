# Refused: duration_s twice, and a seek with target twice (the loader names both lines).
name: duplicate_keys
plant: ../plants/skeleton_double_integrator.yaml
controller: ../controllers/pd_lead_skeleton.yaml
refgen: { profile: step }
duration_s: 0.2
seeks:
  - { at_s: 0.05, target: 10, target: 20 }
duration_s: 0.3
