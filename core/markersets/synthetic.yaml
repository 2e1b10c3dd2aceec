# The marker set of mimic's synthetic performer: 46 markers, at least 3 on every body part, so that
# Arun's fit (paper Sections 4 and 6) is possible for each part on its own.
#
#   head:    LFHD/RFHD front left/right, BHD back of the head.
#   torso:   C7 spinous process, STRN sternum, LSHO/RSHO acromia (the Eq. 4-6 pair).
#   pelvis:  LASI/RASI anterior superior iliac spines, SACR sacrum.
#   upper arm: UPA lateral and UPP posterior upper arm, ELB lateral humeral epicondyle.
#   lower arm: FRM lateral forearm, WRA/WRB radial/ulnar styloid processes.
#   hand:    FIN second metacarpal head, HND back of the hand, THM thumb base.
#   upper leg: THI lateral and THF front thigh, KNE lateral femoral epicondyle.
#   lower leg: SHN lateral shank, TIB front of the tibia, ANK lateral malleolus.
#   foot:    HEE calcaneus, TOE second and MT5 fifth metatarsal heads.
name: synthetic
description: mimic's synthetic performer (46 markers, >= 3 per body part)
parts:
  head: [LFHD, RFHD, BHD]
  torso: [C7, STRN, LSHO, RSHO]
  pelvis: [LASI, RASI, SACR]
  l_upper_arm: [LUPA, LUPP, LELB]
  l_lower_arm: [LFRM, LWRA, LWRB]
  l_hand: [LFIN, LHND, LTHM]
  r_upper_arm: [RUPA, RUPP, RELB]
  r_lower_arm: [RFRM, RWRA, RWRB]
  r_hand: [RFIN, RHND, RTHM]
  l_upper_leg: [LTHI, LTHF, LKNE]
  l_lower_leg: [LSHN, LTIB, LANK]
  l_foot: [LHEE, LTOE, LMT5]
  r_upper_leg: [RTHI, RTHF, RKNE]
  r_lower_leg: [RSHN, RTIB, RANK]
  r_foot: [RHEE, RTOE, RMT5]
shoulders: {left: LSHO, right: RSHO}
strip_prefix: true
