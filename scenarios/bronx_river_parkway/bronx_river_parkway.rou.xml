<?xml version="1.0" encoding="UTF-8"?>
<!-- Demand, drawn from SUMO's random number generator under the seed the run records (SUMO option seed).
     Main road: Poisson arrivals at 0.2 veh/s (720 veh/h); minGap 45 m with length 5 m makes SUMO
     insert a vehicle only when it is at least 50 m (plus its safe gap) behind the previous one,
     so main-road spacings start above 50 m (seed Section 5.1). Collisions are counted on real
     overlaps (collision.mingap-factor 0), so minGap plays no part in them. Speed factors spread
     the departure speeds over about 27-33 m/s around v* = 30 m/s (seed Section 4's box is
     27-34 m/s). Ramp: Poisson 0.08 veh/s (288 veh/h), departing at about 20-25 m/s.
     maxSpeed 40 m/s stays above v_max = 35 m/s so that SUMO never caps a commanded speed;
     accel and decel are the seed's bounds, used only by SUMO's own model (the baseline).
     Main-road tau 0.1 s (one step): SUMO's secure gap at insertion is minGap + v tau, so the
     road inserts at most v / (length + minGap + v tau) = 30 / 53 = 0.566 veh/s; with tau 1 s
     it was 30 / 80 = 0.375 veh/s, below peak demand (0.4-0.5 veh/s). The daemon drives the
     controlled main-road vehicles itself, so tau acts at insertion and on the vehicles SUMO
     drives (plain SUMO, uncontrolled vehicles in mixed traffic). mergemu run's main-flow and
     ramp-flow options run a copy of this file with other rates (docs/daemon.md, "Demand"). -->
<routes>
  <vType id="main_car" length="5.00" minGap="45.00" accel="3.5" decel="4.0" emergencyDecel="9.0"
         sigma="0.0" tau="0.1" maxSpeed="40.00" speedFactor="normc(1.0,0.04,0.9,1.1)"/>
  <vType id="ramp_car" length="5.00" minGap="15.00" accel="3.5" decel="4.0" emergencyDecel="9.0"
         sigma="0.0" tau="1.0" maxSpeed="40.00" speedFactor="normc(0.9,0.04,0.8,1.0)"/>
  <route id="main" edges="main_up main_down"/>
  <route id="ramp" edges="ramp main_down"/>
  <flow id="main" type="main_car" route="main" begin="0" end="3600" period="exp(0.2)"
        departLane="0" departPos="base" departSpeed="desired"/>
  <flow id="ramp" type="ramp_car" route="ramp" begin="0" end="3600" period="exp(0.08)"
        departLane="0" departPos="base" departSpeed="desired"/>
</routes>
