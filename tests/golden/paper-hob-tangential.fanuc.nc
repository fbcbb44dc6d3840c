%
O0001 (wormcam program: paper m8 z1/z30 wheel tangential)
(wormcam hobbing program: wheel of design 'paper m8 z1/z30', tangential infeed, tool: fly cutter)
(units: mm, mm/min, deg, rpm, s, X = centre distance, Y = hob along its axis, A = swivel, B = hob, C = table)
(wheel 30 teeth, hob 1 thread[s] right hand, axial module 8 mm)
(cross angle 90.000000 deg = swivel +0.000000 deg from 90)
(table:hob = -1:30 [signed, exact], hob 132 rpm, table 4.4 rpm)
(differential 0.477464829276 deg of table per mm of Y)
G80
G17 G21 G40 G49 G90 G94 (mm, deg, X = centre distance)
G00 X180.920
G00 A0.000
G00 Y-76.524
G00 X160.000
G97 S132 M3 (hob spindle)
G81 T30 L-1 Q8.00000 P90.0000 (helical compensation on Y: parameter 7709 = Y)
(tangential feed 0.5 mm per table revolution)
G01 Y76.524 F2.2000
(generation: 2 table revolutions)
G04 P27273 (ms)
G00 X180.920
G80
M5 (hob spindle)
M30
%
