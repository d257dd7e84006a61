# guffd's config file (deploy/guffd.json, kept identical by tests/net/deploy_test.cpp), mounted at
# /etc/guff/guffd.json. Format: "Config file" in docs/network.md.
apiVersion: v1
kind: ConfigMap
metadata:
  name: guffd-config
  labels:
    app.kubernetes.io/name: guffd
data:
  guffd.json: |
    {
      "format": "guff.guffd.config.v1",
      "listen": "0.0.0.0:7777",
      "tick_rate": 60,
      "max_fps": 60,
      "max_streams": 256,
      "max_characters": 20000,
      "tick_budget_share": 0.75,
      "threads": 2,
      "log_level": "info",
      "demo": false,
      "demo_soldiers": 12,
      "token_file": "/etc/guff/secret/tokens",
      "tls_cert": "/etc/guff/secret/tls.crt",
      "tls_key": "/etc/guff/secret/tls.key",
      "snapshot_in": null,
      "snapshot_out": null,
      "snapshot_every": 0,
      "snapshot_download_seconds": 120,
      "types": [],
      "http": null
    }
