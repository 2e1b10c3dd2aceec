# The marker naming of OpenSim's example data (opensim-org/opensim-models): the gait2354 / gait2392
# and Hamner 2010 pipelines (subject01 and subject02 static and motion trials: 41 markers in motion,
# 49 in the static trials with the medial/lateral knee and ankle markers), and the Rajagopal 2016
# full-body pipeline (static_walk_1, motion_capture_walk), whose other spellings are aliases below.
# The files are Y up (OpenSim's convention); the tools detect the up axis from the data.
#
# Placement by bone:
#   head:    R/L.Temple temples, Top.Head vertex (OpenSim's gait2354 puts Top.Head on its torso,
#            which has no head; here the head is a part of its own).
#   torso:   Sternum, R/L.Acromium acromia (the Eq. 4-6 pair; Rajagopal: R/L.Shoulder),
#            R/L.Clavicle (Rajagopal), C7 spinous process (Rajagopal run trial).
#   pelvis:  R/L.ASIS anterior superior iliac spines, V.Sacral sacrum (Rajagopal: S2), R/L.PSIS.
#   upper arm: Bicep (Rajagopal: Biceps) lateral upper arm, Elbow lateral humeral epicondyle,
#            MElbow medial epicondyle.
#   lower arm: Wrist.Med / Wrist.Lat ulnar and radial styloid processes; Rajagopal: Forearm, Wrist.
#   upper leg: Thigh.Upper / Thigh.Front / Thigh.Rear thigh cluster (Rajagopal: TH1-TH4),
#            Knee.Lat / Knee.Med femoral epicondyles (Rajagopal: Knee, MKnee).
#   lower leg: Shank.Upper / Shank.Front / Shank.Rear shank cluster (Rajagopal: SH1-SH4),
#            Ankle.Lat / Ankle.Med malleoli (Rajagopal: Ankle, MAnkle).
#   foot:    Heel calcaneus, Midfoot.Sup / Midfoot.Lat midfoot, Toe.Tip, Toe.Lat (fifth metatarsal
#            head; Rajagopal: MT5), Toe.Med (first metatarsal head).
#
# Rajagopal's static trial also stores computed points (hip and knee joint centres, ground
# projections, midpoints); they are ignored. There are no hand markers: the wrists stay at the
# markers' midpoint (calibrate.h, PlaceWristAxes).
name: opensim
description: OpenSim example data (gait2354, Hamner, Rajagopal)
parts:
  head: [R.Temple, L.Temple, Top.Head]
  torso: [Sternum, R.Acromium, L.Acromium, R.Clavicle, L.Clavicle, C7]
  pelvis: [R.ASIS, L.ASIS, V.Sacral, R.PSIS, L.PSIS]
  l_upper_arm: [L.Bicep, L.Elbow, L.MElbow]
  l_lower_arm: [L.Wrist.Med, L.Wrist.Lat, L.Forearm]
  r_upper_arm: [R.Bicep, R.Elbow, R.MElbow]
  r_lower_arm: [R.Wrist.Med, R.Wrist.Lat, R.Forearm]
  l_upper_leg: [L.Thigh.Upper, L.Thigh.Front, L.Thigh.Rear, L.TH4, L.Knee.Lat, L.Knee.Med]
  l_lower_leg: [L.Shank.Upper, L.Shank.Front, L.Shank.Rear, L.SH4, L.Ankle.Lat, L.Ankle.Med]
  l_foot: [L.Heel, L.Midfoot.Sup, L.Midfoot.Lat, L.Toe.Tip, L.Toe.Lat, L.Toe.Med]
  r_upper_leg: [R.Thigh.Upper, R.Thigh.Front, R.Thigh.Rear, R.TH4, R.Knee.Lat, R.Knee.Med]
  r_lower_leg: [R.Shank.Upper, R.Shank.Front, R.Shank.Rear, R.SH4, R.Ankle.Lat, R.Ankle.Med]
  r_foot: [R.Heel, R.Midfoot.Sup, R.Midfoot.Lat, R.Toe.Tip, R.Toe.Lat, R.Toe.Med]
shoulders: {left: L.Acromium, right: R.Acromium}
# static-only markers (medial and lateral knee and ankle) and the Rajagopal-only ones
optional: [R.Clavicle, L.Clavicle, C7, R.PSIS, L.PSIS, L.MElbow, R.MElbow, L.Forearm, R.Forearm,
           L.TH4, R.TH4, L.SH4, R.SH4, L.Knee.Lat, L.Knee.Med, R.Knee.Lat, R.Knee.Med,
           L.Ankle.Lat, L.Ankle.Med, R.Ankle.Lat, R.Ankle.Med, L.Toe.Med, R.Toe.Med]
aliases:
  # Rajagopal 2016 spellings
  R.Shoulder: R.Acromium
  L.Shoulder: L.Acromium
  S2: V.Sacral
  R.Biceps: R.Bicep
  L.Biceps: L.Bicep
  R.Wrist: R.Wrist.Lat
  L.Wrist: L.Wrist.Lat
  R.TH1: R.Thigh.Upper
  R.TH2: R.Thigh.Front
  R.TH3: R.Thigh.Rear
  L.TH1: L.Thigh.Upper
  L.TH2: L.Thigh.Front
  L.TH3: L.Thigh.Rear
  R.Knee: R.Knee.Lat
  R.MKnee: R.Knee.Med
  L.Knee: L.Knee.Lat
  L.MKnee: L.Knee.Med
  R.SH1: R.Shank.Upper
  R.SH2: R.Shank.Front
  R.SH3: R.Shank.Rear
  L.SH1: L.Shank.Upper
  L.SH2: L.Shank.Front
  L.SH3: L.Shank.Rear
  R.Ankle: R.Ankle.Lat
  R.MAnkle: R.Ankle.Med
  L.Ankle: L.Ankle.Lat
  L.MAnkle: L.Ankle.Med
  R.Toe: R.Toe.Tip
  L.Toe: L.Toe.Tip
  R.MT5: R.Toe.Lat
  L.MT5: L.Toe.Lat
ignore:
  - '[RL]_HJC'        # computed hip joint centres (Rajagopal static)
  - '*Ground'         # ground projections (R.HeelGround, L.AnkleJointGround, ...)
  - '*Joint'          # computed joint centres (R.KneeJoint, L.AnkleJoint)
  - 'Mid*'            # MidASIS, MidPSIS, MidClavicle
strip_prefix: true
