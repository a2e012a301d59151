# One case on this machine: the five worker nodes, a record node and a coordinator that hands them the case, all on a
# private DDS domain that only this machine's loopback sees. The coordinator ends the graph when the case
# has its result; its exit status is the run's.
#
#   valvetrack launch launch_configs/single_case.yaml \
#       --set coordinator.cases=[case1/case.yaml] --set coordinator.out=out1
#
# (`valvetrack run` starts this graph itself with those two settings.) Node binaries are looked up in
# $VALVETRACK_NODE_DIR, else beside the valvetrack executable.
name: single_case
domain_id: auto          # a random private id in 100–199: parallel runs do not meet
localhost_only: true
namespace: /vt
stop_timeout_s: 5.0
nodes:
  - name: ingest
    node: ingest
    parameters: {worker_name: local, max_cases: 1}
    # The record node is the run's gate: it relays each case/report once it is recorded, so the run
    # cannot end before its recording holds the report.
    remappings: {case/report: record/case_report}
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
      path: ""             # set with --set record.path=DIR (`valvetrack run`: OUT/recording); empty = record nothing
  - name: coordinator
    node: coordinator
    parameters:
      cases: []            # set with --set coordinator.cases=[a/case.yaml]
      out: ""              # set with --set coordinator.out=DIR
      out_per_case: false  # the one case's files straight into out
      max_cases_per_worker: 1
      exit_when_done: true
    stops_graph: true
