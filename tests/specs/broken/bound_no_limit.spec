# expect: 25:1: the bounds block declares no limit
vehicle Mini
import "models/stimulus/crossing.bvm"
behaviour {
  requirement GO "go toward the mate"
  scenario RLD { motion right_to_left distancing action (L-,R+) exercises GO }
}
partitions {
  partition p realizes GO
}
circuit {
  sensor bR bearing R
  neuron A in p threshold 1
  synapse bR -> A excitatory weight 1 delay 0
  output A
}
actuation exclusive {
  case (L-,R+) when A traces GO
  otherwise (L+,R+) traces GO
}
table T {
  columns A
  row RLD: 1
}
bounds { }
