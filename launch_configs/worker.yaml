# A worker only: the five worker nodes and a record node, for a machine that joins another machine's
# cohort. Use the same ROS_DOMAIN_ID as the machine running cohort.yaml; the network between the two
# must carry UDP multicast (DDS discovery) and unicast on the RTPS ports of that domain. Runs until
# stopped (Ctrl-C or SIGTERM); a crashed node is restarted, and the coordinator gives its case to
# another worker meanwhile. Each case is recorded beside its files (OUT/<case>/recording).
#
#   export ROS_DOMAIN_ID=42
#   valvetrack launch launch_configs/worker.yaml --set ingest.worker_name=lab-pc-2
name: worker
domain_id: env
localhost_only: false
namespace: /vt/worker
stop_timeout_s: 10.0
nodes:
  - name: ingest
    node: ingest
    parameters: {worker_name: "", max_cases: 1}   # empty name = host name and pid
    # A case's result goes back once its report is in the recording (the record node relays it).
    remappings: {case/report: record/case_report}
    restart: {policy: on-failure, max_restarts: 3, delay_s: 1.0}
  - name: medial
    node: medial
    restart: {policy: on-failure, max_restarts: 3, delay_s: 1.0}
  - name: fesim
    node: fesim
    restart: {policy: on-failure, max_restarts: 3, delay_s: 1.0}
  - name: register
    node: register
    restart: {policy: on-failure, max_restarts: 3, delay_s: 1.0}
  - name: strain
    node: strain
    restart: {policy: on-failure, max_restarts: 3, delay_s: 1.0}
  - name: record
    node: record
    parameters:
      # One recording per run, beside the case's files (OUT/<case>/recording; a case run again
      # into the same out dir gets recording-2, …). --set record.path="" records nothing.
      path: "{out_dir}/recording"
    restart: {policy: on-failure, max_restarts: 3, delay_s: 1.0}
