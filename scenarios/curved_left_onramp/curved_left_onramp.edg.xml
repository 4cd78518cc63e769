<?xml version="1.0" encoding="UTF-8"?>
<!-- One lane each. The arc is drawn as shape points every 0.025 rad (25 m), so its direction
     changes by at most 1.4 degrees from one piece to the next and the main road runs (almost)
     straight through the merge junction, while the ramp turns 12 degrees into it. Internal
     links are kept (curved_left_onramp.netccfg): distances run through the junction's internal
     lanes. Lengths are netconvert's own. -->
<edges>
  <edge id="arc_in" from="west" to="merge" numLanes="1" speed="30.00" priority="2"
        shape="-564.64,174.66 -543.83,160.81 -522.69,147.48 -501.21,134.68 -479.43,122.42 -457.34,110.71 -434.97,99.55 -412.32,88.96 -389.42,78.94 -366.27,69.49 -342.90,60.63 -319.31,52.35 -295.52,44.66 -271.55,37.57 -247.40,31.09 -223.11,25.21 -198.67,19.93 -174.11,15.27 -149.44,11.23 -124.67,7.80 -99.83,5.00 -74.93,2.81 -49.98,1.25 -25.00,0.31 0.00,0.00"/>
  <edge id="left_ramp" from="ramp_start" to="merge" numLanes="1" speed="25.00" priority="1"/>
  <edge id="arc_out" from="merge" to="north_east" numLanes="1" speed="30.00" priority="2"
        shape="0.00,0.00 25.00,0.31 49.98,1.25 74.93,2.81 99.83,5.00 124.67,7.80 149.44,11.23 174.11,15.27 198.67,19.93 223.11,25.21 247.40,31.09 271.55,37.57 295.52,44.66 319.31,52.35 342.90,60.63 366.27,69.49 389.42,78.94 412.32,88.96 434.97,99.55 457.34,110.71 479.43,122.42 501.21,134.68 522.69,147.48 543.83,160.81 564.64,174.66 585.10,189.04 605.19,203.92 624.90,219.29 644.22,235.16 663.14,251.50 681.64,268.31 699.72,285.58 717.36,303.29"/>
</edges>
