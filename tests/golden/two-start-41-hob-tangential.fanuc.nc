%
O0001 (wormcam program: paper m8 z1/z30 wheel tangential)
(wormcam hobbing program: wheel of design 'paper m8 z1/z30', tangential infeed, tool: fly cutter)
(units: mm, mm/min, deg, rpm, s, X = centre distance, Y = hob along its axis, A = swivel, B = hob, C = table)
(wheel 41 teeth, hob 2 thread[s] right hand, axial module 4 mm)
(cross angle 90.000000 deg = swivel +0.000000 deg from 90)
(table:hob = -2:41 [signed, exact], hob 265 rpm, table 12.9268 rpm)
(differential 0.698729018452 deg of table per mm of Y)
G80
G17 G21 G40 G49 G90 G94 (mm, deg, X = centre distance)
G00 X115.000
G00 A0.000
G00 Y-46.060
G00 X102.000
G97 S265 M3 (hob spindle)
G81 T41 L-2 Q4.00000 P90.0000 (helical compensation on Y: parameter 7709 = Y)
(tangential feed 0.5 mm per table revolution)
G01 Y46.060 F6.4634
(generation: 2 table revolutions)
G04 P9283 (ms)
G00 X115.000
G80
M5 (hob spindle)
M30
%
