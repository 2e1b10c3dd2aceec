# Vicon Plug-in-Gait full body (including the "FullBody Ai" upper-arm and forearm markers).
#
# Placement by bone:
#   head:    LFHD/RFHD front of the head above the temples, LBHD/RBHD back of the head.
#   torso:   C7 and T10 spinous processes, CLAV jugular notch, STRN xiphoid, RBAK middle of the
#            right scapula (asymmetric), LSHO/RSHO acromio-clavicular joints (torso, as in cmu.yaml).
#            LBAK (left scapula) appears in some Vicon Workstation files (btk/parameterOverflow.c3d).
#   upper arm: UPA lateral upper arm, ELB lateral epicondyle of the humerus.
#   lower arm: FRM lateral forearm, WRA/WRB radial/ulnar styloid processes.
#   hand:    FIN just below the head of the second metacarpal.
#   pelvis:  ASI anterior superior iliac spines, PSI posterior superior iliac spines; SACR, the
#            midpoint of the PSIS, replaces LPSI/RPSI in some sessions.
#   upper leg: THI lateral thigh, KNE lateral femoral epicondyle (KNEin: medial epicondyle).
#   lower leg: TIB lateral shank, ANK lateral malleolus (ANKin: medial malleolus).
#   foot:    HEE calcaneus, TOE head of the second metatarsal.
#
# Nexus and Workstation also store Plug-in-Gait model outputs as points (segment origins and axis
# points such as PELO/LFEA, joint angles, forces, moments, powers, centre of mass); they are ignored.
name: plug_in_gait
description: Vicon Plug-in-Gait full body (with FullBody Ai UPA/FRM)
parts:
  head: [LFHD, RFHD, LBHD, RBHD]
  torso: [C7, T10, CLAV, STRN, RBAK, LBAK, LSHO, RSHO]
  pelvis: [LASI, RASI, LPSI, RPSI, SACR]
  l_upper_arm: [LUPA, LELB]
  l_lower_arm: [LFRM, LWRA, LWRB]
  l_hand: [LFIN]
  r_upper_arm: [RUPA, RELB]
  r_lower_arm: [RFRM, RWRA, RWRB]
  r_hand: [RFIN]
  l_upper_leg: [LTHI, LKNE, LKNEin]
  l_lower_leg: [LTIB, LANK, LANKin]
  l_foot: [LHEE, LTOE]
  r_upper_leg: [RTHI, RKNE, RKNEin]
  r_lower_leg: [RTIB, RANK, RANKin]
  r_foot: [RHEE, RTOE]
shoulders: {left: LSHO, right: RSHO}
# Markers of variants of the protocol: the plain full-body set has no UPA/FRM, a session uses either
# SACR or LPSI/RPSI, and only some labs place medial knee and ankle markers.
optional: [LBAK, SACR, LPSI, RPSI, LUPA, RUPA, LFRM, RFRM, LKNEin, RKNEin, LANKin, RANKin]
aliases:
  LFRA: LFRM   # older spelling of the forearm marker (Vicon Workstation)
  RFRA: RFRM
ignore:
  - '\*[0-9]*'          # unlabelled trajectories (*17, *113, ...)
  - '*Angles'           # joint angles (LHipAngles, ...)
  - '*Angle'            # LAbsAnkleAngle, RAbsAnkleAngle
  - '*Force'            # joint and ground reaction forces
  - '*Moment'
  - '*Power'
  - '*GRF'              # LNormalisedGRF
  - 'CentreOfMass*'     # CentreOfMass, CentreOfMassFloor
  # segment origin (O) and anterior (A), lateral (L), proximal (P) axis points of the model
  - 'PEL[OALP]'
  - 'HED[OALP]'
  - 'TRX[OALP]'
  - '[LR]CL[OALP]'
  - '[LR]HU[OALP]'
  - '[LR]RA[OALP]'
  - '[LR]HN[OALP]'
  - '[LR]FE[OALP]'
  - '[LR]TI[OALP]'
  - '[LR]FO[OALP]'
  - '[LR]TO[OALP]'
strip_prefix: true
