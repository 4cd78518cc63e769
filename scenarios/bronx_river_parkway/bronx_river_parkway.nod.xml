<?xml version="1.0" encoding="UTF-8"?>
<!-- Bronx River Parkway northbound at junction 8E (Allerton Avenue / Mosholu Parkway), drawn by
     hand: see README.md for which figures are facts and which are assumptions. Local metres,
     y pointing north (the direction of travel), the merge point at the origin. -->
<nodes>
  <!-- 600 m of parkway before the merge (assumed). -->
  <node id="south" x="0.00" y="-600.00" type="priority"/>
  <!-- The on-ramp starts 250 m before the merge, joining from the right (east) at 15 degrees:
       (250 sin 15, -250 cos 15) = (64.70, -241.48) (assumed, within 150-300 m and <= 20 deg). -->
  <node id="ramp_start" x="64.70" y="-241.48" type="priority"/>
  <!-- A zipper node keeps the uncontrolled baseline moving (docs/sumo.md, "Merge node type"). -->
  <node id="merge" x="0.00" y="0.00" type="zipper"/>
  <!-- 1000 m after the merge for the platoon to settle (assumed). -->
  <node id="north" x="0.00" y="1000.00" type="priority"/>
</nodes>
