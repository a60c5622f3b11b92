1 ' scanpost 0.1.0
2 ' part: plate.stl
3 ' scanner: Kreon Zephyr II, laser width 77 mm, standoff 60 mm, pass interval 65.450 mm, isovscan
4 ' robot: Mitsubishi Electric MELFA RV-7FRL (rv-7frl)
5 ' scan speed 30 mm/s, estimated cycle time 9.7 s
6 ' Tool: the scanner TCP on the flange (X,Y,Z mm, A,B,C deg: R = Rz(C)*Ry(B)*Rx(A))
7 Tool (0.000,0.000,160.000,0.000,0.000,0.000)
8 ' payload: Kreon Zephyr II, 0.500 kg, centre of gravity X 0.00, Y 0.00, Z 55.00 mm on the flange
9 ' payload: set these in parameter HNDDAT1 (weight kg, size X,Y,Z mm, centre of gravity X,Y,Z mm); LoadSet selects it
10 LoadSet 1,0
11 ' Ovrd 100: Spd is the scan speed itself; the timing's override is on joint moves (JOvrd)
12 Ovrd 100
13 JOvrd 100
14 Accel 100,100
15 M_Out(1)=0
16 Mov JHome ' home
17 ' pass 1: approach
18 Mov P1
19 ' pass 1: run-in start
20 Mov P2
21 ' pass 1: scanning starts here
22 Spd 30.00
23 Cnt 1,0.5,0.5
24 Mvs P3
25 Mvs P4 Wth M_Out(1)=1
26 ' pass 1: scanning ends, run-out
27 Cnt 0
28 Mvs P5 Wth M_Out(1)=0
29 ' pass 1: retract
30 Mov P6
31 ' pass 2: approach
32 Mov P7
33 ' pass 2: run-in start
34 Mov P8
35 ' pass 2: scanning starts here
36 Cnt 1,0.5,0.5
37 Mvs P9
38 Mvs P10 Wth M_Out(1)=1
39 ' pass 2: scanning ends, run-out
40 Cnt 0
41 Mvs P11 Wth M_Out(1)=0
42 ' pass 2: retract
43 Mov P12
44 Mov JHome ' home
45 M_Out(1)=0
46 End
P1=(448.000,-52.725,250.000,180.000,0.000,90.000)(7,0)
P2=(448.000,-52.725,200.000,180.000,0.000,90.000)(7,0)
P3=(450.000,-52.725,200.000,180.000,0.000,90.000)(7,0)
P4=(570.000,-52.725,200.000,180.000,0.000,90.000)(7,0)
P5=(572.000,-52.725,200.000,180.000,0.000,90.000)(7,0)
P6=(572.000,-52.725,250.000,180.000,0.000,90.000)(7,0)
P7=(572.000,12.725,250.000,180.000,0.000,90.000)(7,0)
P8=(572.000,12.725,200.000,180.000,0.000,90.000)(7,0)
P9=(570.000,12.725,200.000,180.000,0.000,90.000)(7,0)
P10=(450.000,12.725,200.000,180.000,0.000,90.000)(7,0)
P11=(448.000,12.725,200.000,180.000,0.000,90.000)(7,0)
P12=(448.000,12.725,250.000,180.000,0.000,90.000)(7,0)
JHome=(0.000,0.000,90.000,0.000,90.000,0.000)
