<?xml version="1.0" encoding="UTF-8"?>
<!-- A third network, the worked example of docs/scenarios.md (no real site; every figure is
     assumed). The main road is one lane on an arc of radius 1000 m bending left (centre
     (0, 1000), travel counter-clockwise): 600 m of arc before the merge point at the origin,
     where it heads east (0 deg), and 800 m after it. The ramp joins from the LEFT, straight,
     250 m long at 12 degrees: it starts at (-250 cos 12, 250 sin 12). -->
<nodes>
  <node id="west" x="-564.64" y="174.66" type="priority"/>
  <node id="ramp_start" x="-244.54" y="51.98" type="priority"/>
  <node id="merge" x="0.00" y="0.00" type="zipper"/>
  <node id="north_east" x="717.36" y="303.29" type="priority"/>
</nodes>
