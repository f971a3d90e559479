; stiffmap test sample: a 20 mm square with one rounded corner, then a full circle
%
G21 G90 G17
G0 Z5
G0 X-10 Y-10
G0 Z0.3
G1 X10 Y-10 F1200 E1
G1 X10 Y5 X12 E2
G3 X5 Y10 I-5 J0 E3 ; rounded corner: radius 5 about (5, 5)
G1 X-10 Y10 E4
G1 X-10 Y-10 E5
G0 Z5
G0 X5 Y0
G0 Z0.6
G2 X5 Y0 I-5 J0 (full circle: radius 5 about the origin)
G0 Z5
M30
%
