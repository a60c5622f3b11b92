/PROG  PLATE
/ATTR
OWNER		= MNEDITOR;
COMMENT		= "scanpost";
PROG_SIZE	= 0;
CREATE		= DATE 26-01-01  TIME 00:00:00;
MODIFIED	= DATE 26-01-01  TIME 00:00:00;
FILE_NAME	= ;
VERSION		= 0;
LINE_COUNT	= 51;
MEMORY_SIZE	= 0;
PROTECT		= READ_WRITE;
TCD:  STACK_SIZE	= 0,
      TASK_PRIORITY	= 50,
      TIME_SLICE	= 0,
      BUSY_LAMP_OFF	= 0,
      ABORT_REQUEST	= 0,
      PAUSE_REQUEST	= 0;
DEFAULT_GROUP	= 1,*,*,*,*;
CONTROL_CODE	= 00000000 00000000;
/MN
   1:  !scanpost 0.1.0 ;
   2:  !part: plate.stl ;
   3:  !scanner: Kreon Zephyr II, laser ;
   4:  !width 77 mm, standoff 60 mm, ;
   5:  !pass interval 65.450 mm, ;
   6:  !isovscan ;
   7:  !robot: FANUC LR Mate 200iD ;
   8:  !(lrmate200id) ;
   9:  !scan speed 30 mm/s, estimated ;
  10:  !cycle time 15.1 s ;
  11:  !UTOOL 1 X 0.000 mm ;
  12:  !UTOOL 1 Y 0.000 mm ;
  13:  !UTOOL 1 Z 160.000 mm ;
  14:  !UTOOL 1 W 0.000 deg ;
  15:  !UTOOL 1 P 0.000 deg ;
  16:  !UTOOL 1 R 0.000 deg ;
  17:  !PAYLOAD 1: 0.500 kg, centre of ;
  18:  !gravity X 0.000 Y 0.000 Z 55.000 ;
  19:  !mm on the flange (Kreon Zephyr ;
  20:  !II) ;
  21:  UFRAME_NUM=0 ;
  22:  UTOOL_NUM=1 ;
  23:  PAYLOAD[1] ;
  24:  DO[1]=OFF ;
  25:  !home ;
  26:J P[1] 100% FINE ;
  27:  !pass 1: approach ;
  28:J P[2] 100% FINE ;
  29:  !pass 1: run-in start ;
  30:J P[3] 100% FINE ;
  31:  !pass 1: scanning starts here ;
  32:L P[4] 30mm/sec CNT100 TB 0.00sec,DO[1]=ON ;
  33:L P[5] 30mm/sec CNT100 TB 0.00sec,DO[1]=OFF ;
  34:  !pass 1: scanning ends, run-out ;
  35:L P[6] 30mm/sec FINE ;
  36:  !pass 1: retract ;
  37:J P[7] 100% FINE ;
  38:  !pass 2: approach ;
  39:J P[8] 100% FINE ;
  40:  !pass 2: run-in start ;
  41:J P[9] 100% FINE ;
  42:  !pass 2: scanning starts here ;
  43:L P[10] 30mm/sec CNT100 TB 0.00sec,DO[1]=ON ;
  44:L P[11] 30mm/sec CNT100 TB 0.00sec,DO[1]=OFF ;
  45:  !pass 2: scanning ends, run-out ;
  46:L P[12] 30mm/sec FINE ;
  47:  !pass 2: retract ;
  48:J P[13] 100% FINE ;
  49:  !home ;
  50:J P[14] 100% FINE ;
  51:  DO[1]=OFF ;
/POS
P[1]{
   GP1:
	UF : 0, UT : 1,
	J1=      0.000 deg,	J2=      0.000 deg,	J3=      0.000 deg,
	J4=      0.000 deg,	J5=    -90.000 deg,	J6=      0.000 deg
};
P[2]{
   GP1:
	UF : 0, UT : 1,		CONFIG : 'N U T, 0, 0, 0',
	X =    396.000  mm,	Y =    -52.725  mm,	Z =   -150.000  mm,
	W =    180.000 deg,	P =      0.000 deg,	R =     90.000 deg
};
P[3]{
   GP1:
	UF : 0, UT : 1,		CONFIG : 'N U T, 0, 0, 0',
	X =    396.000  mm,	Y =    -52.725  mm,	Z =   -200.000  mm,
	W =    180.000 deg,	P =      0.000 deg,	R =     90.000 deg
};
P[4]{
   GP1:
	UF : 0, UT : 1,		CONFIG : 'N U T, 0, 0, 0',
	X =    400.000  mm,	Y =    -52.725  mm,	Z =   -200.000  mm,
	W =    180.000 deg,	P =      0.000 deg,	R =     90.000 deg
};
P[5]{
   GP1:
	UF : 0, UT : 1,		CONFIG : 'N U T, 0, 0, 0',
	X =    520.000  mm,	Y =    -52.725  mm,	Z =   -200.000  mm,
	W =    180.000 deg,	P =      0.000 deg,	R =     90.000 deg
};
P[6]{
   GP1:
	UF : 0, UT : 1,		CONFIG : 'N U T, 0, 0, 0',
	X =    524.000  mm,	Y =    -52.725  mm,	Z =   -200.000  mm,
	W =    180.000 deg,	P =      0.000 deg,	R =     90.000 deg
};
P[7]{
   GP1:
	UF : 0, UT : 1,		CONFIG : 'N U T, 0, 0, 0',
	X =    524.000  mm,	Y =    -52.725  mm,	Z =   -150.000  mm,
	W =    180.000 deg,	P =      0.000 deg,	R =     90.000 deg
};
P[8]{
   GP1:
	UF : 0, UT : 1,		CONFIG : 'N U T, 0, 0, 0',
	X =    523.967  mm,	Y =     12.725  mm,	Z =   -150.000  mm,
	W =    180.000 deg,	P =      0.000 deg,	R =     90.000 deg
};
P[9]{
   GP1:
	UF : 0, UT : 1,		CONFIG : 'N U T, 0, 0, 0',
	X =    523.967  mm,	Y =     12.725  mm,	Z =   -200.000  mm,
	W =    180.000 deg,	P =      0.000 deg,	R =     90.000 deg
};
P[10]{
   GP1:
	UF : 0, UT : 1,		CONFIG : 'N U T, 0, 0, 0',
	X =    520.000  mm,	Y =     12.725  mm,	Z =   -200.000  mm,
	W =    180.000 deg,	P =      0.000 deg,	R =     90.000 deg
};
P[11]{
   GP1:
	UF : 0, UT : 1,		CONFIG : 'N U T, 0, 0, 0',
	X =    400.000  mm,	Y =     12.725  mm,	Z =   -200.000  mm,
	W =    180.000 deg,	P =      0.000 deg,	R =     90.000 deg
};
P[12]{
   GP1:
	UF : 0, UT : 1,		CONFIG : 'N U T, 0, 0, 0',
	X =    396.033  mm,	Y =     12.725  mm,	Z =   -200.000  mm,
	W =    180.000 deg,	P =      0.000 deg,	R =     90.000 deg
};
P[13]{
   GP1:
	UF : 0, UT : 1,		CONFIG : 'N U T, 0, 0, 0',
	X =    396.033  mm,	Y =     12.725  mm,	Z =   -150.000  mm,
	W =    180.000 deg,	P =      0.000 deg,	R =     90.000 deg
};
P[14]{
   GP1:
	UF : 0, UT : 1,
	J1=      0.000 deg,	J2=      0.000 deg,	J3=      0.000 deg,
	J4=      0.000 deg,	J5=    -90.000 deg,	J6=      0.000 deg
};
/END
