MODULE plate
  ! scanpost 0.1.0
  ! part: plate.stl
  ! scanner: Kreon Zephyr II, laser width 77 mm, standoff 60 mm, pass interval 65.450 mm, isovscan
  ! robot: ABB IRB 120-3/0.58 (irb120)
  ! scan speed 30 mm/s, estimated cycle time 17.6 s
  ! positions: TCP in the robot base frame (wobj0), mm; orientation quaternion [q1 scalar, q2, q3, q4];
  ! confdata [cf1, cf4, cf6, cfx]; the scanner tool tScan on tool0 (its load: kg, mm, kg*m2)
  ! the scanner trigger: digital output do1 (define it in the I/O configuration)
  ! payload: Kreon Zephyr II
  PERS tooldata tScan := [TRUE,[[0.000,0.000,160.000],[1.000000,0.000000,0.000000,0.000000]],
    [0.500,[0.00,0.00,55.00],[1.000000,0.000000,0.000000,0.000000],0.000000,0.000000,0.000000]];
  CONST jointtarget jScanHome := [[0.0000,0.0000,0.0000,0.0000,90.0000,0.0000],[9E9,9E9,9E9,9E9,9E9,9E9]];
  CONST speeddata vScan := [30.00,500,5000,1000];
  VAR triggdata tScanOn;
  VAR triggdata tScanOff;
  CONST robtarget p1 := [[296.000,-52.725,150.000],[0.000000,0.707107,0.707107,0.000000],[-1,0,0,0],[9E9,9E9,9E9,9E9,9E9,9E9]];
  CONST robtarget p2 := [[296.000,-52.725,100.000],[0.000000,0.707107,0.707107,0.000000],[-1,0,0,0],[9E9,9E9,9E9,9E9,9E9,9E9]];
  CONST robtarget p3 := [[300.000,-52.725,100.000],[0.000000,0.707107,0.707107,0.000000],[-1,0,0,0],[9E9,9E9,9E9,9E9,9E9,9E9]];
  CONST robtarget p4 := [[420.000,-52.725,100.000],[0.000000,0.707107,0.707107,0.000000],[-1,0,0,0],[9E9,9E9,9E9,9E9,9E9,9E9]];
  CONST robtarget p5 := [[424.000,-52.725,100.000],[0.000000,0.707107,0.707107,0.000000],[-1,0,0,0],[9E9,9E9,9E9,9E9,9E9,9E9]];
  CONST robtarget p6 := [[424.000,-52.725,150.000],[0.000000,0.707107,0.707107,0.000000],[-1,0,0,0],[9E9,9E9,9E9,9E9,9E9,9E9]];
  CONST robtarget p7 := [[423.967,12.725,150.000],[0.000000,0.707107,0.707107,0.000000],[0,0,1,0],[9E9,9E9,9E9,9E9,9E9,9E9]];
  CONST robtarget p8 := [[423.967,12.725,100.000],[0.000000,0.707107,0.707107,0.000000],[0,0,1,0],[9E9,9E9,9E9,9E9,9E9,9E9]];
  CONST robtarget p9 := [[420.000,12.725,100.000],[0.000000,0.707107,0.707107,0.000000],[0,0,1,0],[9E9,9E9,9E9,9E9,9E9,9E9]];
  CONST robtarget p10 := [[300.000,12.725,100.000],[0.000000,0.707107,0.707107,0.000000],[0,0,1,0],[9E9,9E9,9E9,9E9,9E9,9E9]];
  CONST robtarget p11 := [[296.033,12.725,100.000],[0.000000,0.707107,0.707107,0.000000],[0,0,1,0],[9E9,9E9,9E9,9E9,9E9,9E9]];
  CONST robtarget p12 := [[296.033,12.725,150.000],[0.000000,0.707107,0.707107,0.000000],[0,0,1,0],[9E9,9E9,9E9,9E9,9E9,9E9]];
  PROC main()
    ConfJ \On;
    ConfL \Off;
    AccSet 100, 100;
    SetDO do1, 0;
    ! home
    VelSet 100, 5000;
    MoveAbsJ jScanHome\NoEOffs, vmax, fine, tScan;
    ! pass 1: approach
    MoveJ p1, vmax, fine, tScan;
    ! pass 1: run-in start
    MoveJ p2, vmax, fine, tScan;
    ! pass 1: scanning starts here
    TriggIO tScanOn, 0\DOp:=do1, 1;
    TriggL p3, vScan, tScanOn, z0, tScan;
    TriggIO tScanOff, 0\DOp:=do1, 0;
    TriggL p4, vScan, tScanOff, z0, tScan;
    ! pass 1: scanning ends, run-out
    MoveL p5, vScan, fine, tScan;
    ! pass 1: retract
    MoveJ p6, vmax, fine, tScan;
    ! pass 2: approach
    MoveJ p7, vmax, fine, tScan;
    ! pass 2: run-in start
    MoveJ p8, vmax, fine, tScan;
    ! pass 2: scanning starts here
    TriggIO tScanOn, 0\DOp:=do1, 1;
    TriggL p9, vScan, tScanOn, z0, tScan;
    TriggIO tScanOff, 0\DOp:=do1, 0;
    TriggL p10, vScan, tScanOff, z0, tScan;
    ! pass 2: scanning ends, run-out
    MoveL p11, vScan, fine, tScan;
    ! pass 2: retract
    MoveJ p12, vmax, fine, tScan;
    ! home
    MoveAbsJ jScanHome\NoEOffs, vmax, fine, tScan;
    SetDO do1, 0;
  ENDPROC
ENDMODULE
