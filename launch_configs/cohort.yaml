# A cohort: a coordinator and one set of worker nodes (with a record node) on this machine. More workers join from other machines
# with worker.yaml on the same ROS_DOMAIN_ID (the network must carry UDP multicast between them). The
# coordinator gives each worker at most one case at a time, gives a silent worker's case to another one, and
# ends the graph when every case has a result.
#
#   export ROS_DOMAIN_ID=42
#   valvetrack launch launch_configs/cohort.yaml \
#       --set coordinator.cases=[c1/case.yaml,c2/case.yaml] --set coordinator.out=cohort_out
name: cohort
domain_id: env           # ROS_DOMAIN_ID, else 0: the id the other machines use too
localhost_only: false    # workers on other machines must reach us
namespace: /vt/worker
stop_timeout_s: 10.0
nodes:
  - name: ingest
    node: ingest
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
  - name: coordinator
    node: coordinator
    namespace: /vt
    parameters:
      cases: []
      out: ""
      max_cases_per_worker: 1
      worker_timeout_s: 5.0
      wait_for_workers_s: 30.0
      exit_when_done: true
    stops_graph: true
