# expect: 7:44: contract 'chase': assumption 'speed >= 0.3' is not of the form 'speed LOW .. HIGH'
vehicle Mini
import "models/stimulus/crossing.bvm"
behaviour {
  requirement GO "go toward the mate"
  scenario RLD { motion right_to_left distancing action (L-,R+) exercises GO }
  contract chase { episode retreat  assume speed >= 0.3  guarantee follow-toward  exercises GO }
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
synth {
  thresholds 1..3
  allow bearing -> p
  require perception
}
