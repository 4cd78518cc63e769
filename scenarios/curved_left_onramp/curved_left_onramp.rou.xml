<?xml version="1.0" encoding="UTF-8"?>
<!-- Demand from SUMO's generator under the run's seed. Main road: Poisson 0.15 veh/s (540 veh/h),
     inserted at least 50 m apart (length 4.5 m + minGap 45.5 m); ramp: Poisson 0.1 veh/s
     (360 veh/h). Cars are 4.5 m long, under the controller's L = 5 m (docs/scenarios.md: a
     vehicle longer than L is refused by check-scenario). maxSpeed 40 m/s stays above
     v_max = 35 m/s so that SUMO never caps a commanded speed. -->
<routes>
  <vType id="car" length="4.50" minGap="45.50" accel="3.5" decel="4.0" emergencyDecel="9.0"
         sigma="0.0" tau="1.0" maxSpeed="40.00" speedFactor="normc(1.0,0.04,0.9,1.1)"/>
  <vType id="ramp_car" length="4.50" minGap="15.00" accel="3.5" decel="4.0" emergencyDecel="9.0"
         sigma="0.0" tau="1.0" maxSpeed="40.00" speedFactor="normc(0.9,0.04,0.8,1.0)"/>
  <route id="main" edges="arc_in arc_out"/>
  <route id="ramp" edges="left_ramp arc_out"/>
  <flow id="main" type="car" route="main" begin="0" end="3600" period="exp(0.15)"
        departLane="0" departPos="base" departSpeed="desired"/>
  <flow id="ramp" type="ramp_car" route="ramp" begin="0" end="3600" period="exp(0.1)"
        departLane="0" departPos="base" departSpeed="desired"/>
</routes>
