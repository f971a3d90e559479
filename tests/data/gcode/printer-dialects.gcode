; printer G-code of the kinds slicers write (lines taken from PrusaSlicer, OrcaSlicer, Cura)
M201 X500 Y500 Z100 E5000 ; sets maximum accelerations, mm/sec^2
M203 X500 Y500 Z12 E120 ; sets maximum feedrates, mm / sec
M204 P1250 R1250 T1250 ; sets acceleration (P, T) and retract acceleration (R), mm/sec^2
M205 X8.00 Y8.00 Z0.40 E4.50 ; sets the jerk limits, mm/sec
M140 S60
M190 S60
M104 S215
M109 S215
M117 Printing... (50%
EXCLUDE_OBJECT_DEFINE NAME=cube CENTER=10,10
G90
M83
G28 W ; home all without mesh bed level
G1 Z0.2 F720
G1 X0 Y0 F3000
T0
M106 S255
G1 X20 Y0 E1.0 F1200
G2 X20 Y20 I0 J10 E1.5
M73 P1 R70
G1 X0 Y20 E1.0
G10 ; firmware retract
G1 X0 Y10 F9000
G11 ; firmware unretract
G1 X10 Y10 E0.5
G1 E-0.8 F2100
G1 Z0.4 F720
G1 X10 Y0 F9000
G1 E0.8 F2100
G1 X0 Y0 E0.5
M205 X5 Y5
G92 E0
M82
G1 X5 Y5 E0.3
G1 X5 Y10 E0.3
G1 X5 Y15 E0.6
M84 X Y E ; disable motors
M107
T1
M117 Done
