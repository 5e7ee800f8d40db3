# expect: bad_event.yaml:5:11: 'events[0].type' = 'earthquake' is not one of: tip_impulse, cart_push, sensor_noise, encoder_glitch, set_point
plant:
  parameters: ../../../scenarios/params/rig.yaml
events:
  - type: earthquake
    t_s: 1
