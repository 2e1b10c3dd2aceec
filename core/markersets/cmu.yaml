# The CMU Graphics Lab 41-marker Vicon set (Vicon "HumanRT" / "HumanRTKm" marker sets), also used by
# HDM05 (Bonn). A Plug-in-Gait-like layout with waist markers (FWT, BWT) instead of ASIS/PSIS and
# extra shank (SHN) and fifth-metatarsal (MT5) markers.
#
# Placement by bone:
#   head:    LFHD/RFHD front of the head above the temples, LBHD/RBHD back of the head.
#   torso:   C7 and T10 spinous processes, CLAV jugular notch, STRN xiphoid, RBAC right scapula
#            (asymmetric, for left/right recognition), LSHO/RSHO acromio-clavicular joints: the
#            acromion moves with the shoulder girdle, which the model treats as part of the torso.
#   upper arm: UPA lateral upper arm, ELB lateral epicondyle of the humerus.
#   lower arm: FRM lateral forearm, WRA/WRB radial/ulnar styloid processes.
#   hand:    FIN dorsum of the hand below the head of the second metacarpal.
#   pelvis:  FWT/BWT front/back waist, over the anterior/posterior superior iliac spines.
#   upper leg: THI lateral thigh, KNE lateral femoral epicondyle.
#   lower leg: SHN lateral shank, ANK lateral malleolus.
#   foot:    HEE calcaneus, TOE head of the second metatarsal, MT5 head of the fifth metatarsal.
#
# With this set the upper arms, hands, upper legs and lower legs carry fewer than 3 markers; their
# poses come through the chain (Section 4), not from Arun's fit of their own markers.
name: cmu
description: CMU / HDM05 41-marker Vicon full-body set
parts:
  head: [LFHD, RFHD, LBHD, RBHD]
  torso: [C7, T10, CLAV, STRN, RBAC, LSHO, RSHO]
  pelvis: [LFWT, RFWT, LBWT, RBWT]
  l_upper_arm: [LUPA, LELB]
  l_lower_arm: [LFRM, LWRA, LWRB]
  l_hand: [LFIN]
  r_upper_arm: [RUPA, RELB]
  r_lower_arm: [RFRM, RWRA, RWRB]
  r_hand: [RFIN]
  l_upper_leg: [LTHI, LKNE]
  l_lower_leg: [LSHN, LANK]
  l_foot: [LHEE, LTOE, LMT5]
  r_upper_leg: [RTHI, RKNE]
  r_lower_leg: [RSHN, RANK]
  r_foot: [RHEE, RTOE, RMT5]
shoulders: {left: LSHO, right: RSHO}
aliases:
  RBAK: RBAC   # the Plug-in-Gait spelling of the scapula marker
ignore:
  - '\*[0-9]*'   # unlabelled trajectories (HDM05 files have *0 *1 *2)
  - '*-[0-9]*'   # second copies of a label (CMU 01_01.c3d has RBAC-1, never visible)
# Labels may carry a subject prefix ("male:", "Male:", "TakeoMonday:", "Justin:", "Bastian:").
strip_prefix: true
