# A real single-node Slurm cluster (needs root, slurm-wlm and munge): label `distributed`.
add_test(NAME distributed.slurm
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test_slurm.sh $<TARGET_FILE:cdnc> ${PROJECT_SOURCE_DIR})
set_tests_properties(distributed.slurm PROPERTIES LABELS distributed SKIP_RETURN_CODE 77 TIMEOUT 600 RUN_SERIAL TRUE)

# The Kubernetes manifest, parsed as YAML (there is no cluster here).
add_test(NAME distributed.kubernetes_manifest
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_kubernetes.py
                 ${PROJECT_SOURCE_DIR}/deploy/kubernetes/study-job.yaml $<TARGET_FILE:cdnc>)
set_tests_properties(distributed.kubernetes_manifest PROPERTIES LABELS distributed)
