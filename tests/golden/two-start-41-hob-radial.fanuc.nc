%
O0001 (wormcam program: paper m8 z1/z30 wheel radial)
(wormcam hobbing program: wheel of design 'paper m8 z1/z30', radial infeed, tool: hob)
(units: mm, mm/min, deg, rpm, s, X = centre distance, Y = hob along its axis, A = swivel, B = hob, C = table)
(wheel 41 teeth, hob 2 thread[s] right hand, axial module 4 mm)
(cross angle 90.000000 deg = swivel +0.000000 deg from 90)
(table:hob = -2:41 [signed, exact], hob 265 rpm, table 12.9268 rpm)
G80
G17 G21 G40 G49 G90 G94 (mm, deg, X = centre distance)
G00 X115.000
G00 A0.000
G00 Y0.000
G97 S265 M3 (hob spindle)
G81 T41 L-2
(radial infeed 0.2 mm per table revolution)
G01 X102.000 F2.5854
(generation: 2 table revolutions at full depth)
G04 P9283 (ms)
G00 X115.000
G80
M5 (hob spindle)
M30
%
