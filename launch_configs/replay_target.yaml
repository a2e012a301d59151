# The step nodes of one worker without its front door: a fresh graph for a replayed case.
# `valvetrack replay REC --topics inputs --out DIR --domain-id 42` publishes the recorded inputs
# (case/info, the frames and segmentations), and these nodes run the case again as if live; the
# strain node writes the case's files into DIR (the replay's rewritten out_dir), the record node
# records the new run (audit it with `valvetrack audit`).
#
#   valvetrack launch launch_configs/replay_target.yaml --set record.path=DIR/recording
#
# The graph runs until stopped (Ctrl-C).
name: replay_target
domain_id: 42
localhost_only: true
namespace: /vt
stop_timeout_s: 5.0
nodes:
  - name: medial
    node: medial
  - name: fesim
    node: fesim
  - name: register
    node: register
  - name: strain
    node: strain
  - name: record
    node: record
    parameters:
      path: ""             # set with --set record.path=DIR; empty = record nothing
