# The token file and the TLS pair, mounted at /etc/guff/secret (see deploy/guffd.json).
# Do not commit real values: create the Secret from files instead, e.g.
#   kubectl create secret generic guffd-secret \
#     --from-file=tokens=./tokens --from-file=tls.crt=./server.pem --from-file=tls.key=./server.key
# The placeholders below only show the shape; guffd refuses to start with them (no valid PEM).
apiVersion: v1
kind: Secret
metadata:
  name: guffd-secret
  labels:
    app.kubernetes.io/name: guffd
type: Opaque
stringData:
  tokens: |
    # one token per line; clients send "authorization: Bearer TOKEN"
    REPLACE-WITH-A-LONG-RANDOM-TOKEN
  tls.crt: |
    -----BEGIN CERTIFICATE-----
    REPLACE: the server certificate (PEM), its SAN naming the Service (guffd, guffd.NAMESPACE.svc)
    -----END CERTIFICATE-----
  tls.key: |
    -----BEGIN PRIVATE KEY-----
    REPLACE: the server key (PEM)
    -----END PRIVATE KEY-----
