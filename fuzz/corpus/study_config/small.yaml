scenario: {duration: 5, ts: 0.01, plant: rigid, initial_deg: [-5, 10, 10, 10]}
controllers: [pid_pid, ampc_lqg]
