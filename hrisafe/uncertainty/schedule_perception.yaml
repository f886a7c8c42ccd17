# The camera of a gain schedule (thesis section 7.2): how often, how late and how reliably the
# perception names the region nearest the tool (the arm's own imperfections are
# gen3_realistic's). Units are those of the scenario keys.
name: schedule_perception
description: >-
  Perception of the region nearest the tool: 0-20 % of frames naming a wrong region,
  0.05-0.3 s latency, 0-10 % lost frames.
parameters:
  perception.misclassification_rate:
    distribution: uniform
    low: 0.0
    high: 0.2
    source: >-
      ASSUMPTION: a body-part classifier on a depth or RGB camera names the wrong part on a few
      per cent of frames near boundaries between parts (hand and forearm touch); 20 % is a poor
      classifier, the bound the schedule must still survive.
  perception.latency:
    distribution: uniform
    low: 0.05
    high: 0.3
    source: >-
      ASSUMPTION: exposure, transfer and a network's inference on an embedded GPU take 50-300 ms
      from exposure to report.
  perception.drop_rate:
    distribution: uniform
    low: 0.0
    high: 0.1
    source: >-
      ASSUMPTION: frames lost to occlusion or a missed deadline, up to one in ten.
