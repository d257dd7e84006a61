# guffd: one replica (the world is authoritative and in memory: replicas would be separate worlds).
# Needs Kubernetes >= 1.24 for gRPC probes.
apiVersion: apps/v1
kind: Deployment
metadata:
  name: guffd
  labels:
    app.kubernetes.io/name: guffd
spec:
  replicas: 1
  strategy:
    type: Recreate            # never two worlds at once
  selector:
    matchLabels:
      app.kubernetes.io/name: guffd
  template:
    metadata:
      labels:
        app.kubernetes.io/name: guffd
    spec:
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        fsGroup: 10001                    # the Secret's files (mode 0440) are readable by guffd's group
        seccompProfile:
          type: RuntimeDefault
      terminationGracePeriodSeconds: 15   # guffd ends streams, writes a snapshot if set, then stops (3 s deadline)
      containers:
        - name: guffd
          image: guff/guffd:dev           # docker build -f deploy/Dockerfile -t guff/guffd:dev .
          imagePullPolicy: IfNotPresent
          args: ["--config", "/etc/guff/guffd.json"]
          ports:
            - name: grpc
              containerPort: 7777
              protocol: TCP
          # The kubelet's gRPC probes speak plaintext gRPC to grpc.health.v1 (Kubernetes' built-in gRPC
          # probes take no TLS or auth settings). With TLS on, as in deploy/guffd.json, they would fail
          # the handshake, so the probes here check the port (tcpSocket). When guffd runs without TLS
          # (tls_cert/tls_key null, TLS terminated by a mesh or proxy in front), use the gRPC probes:
          #   readinessProbe:
          #     grpc:
          #       port: 7777
          #     periodSeconds: 5
          #   livenessProbe:
          #     grpc:
          #       port: 7777
          #     initialDelaySeconds: 5
          #     periodSeconds: 10
          readinessProbe:
            tcpSocket:
              port: grpc
            periodSeconds: 5
          livenessProbe:
            tcpSocket:
              port: grpc
            initialDelaySeconds: 5
            periodSeconds: 10
          resources:
            requests:
              cpu: "1"
              memory: 256Mi
            limits:
              memory: 1Gi                  # gRPC's transport memory is capped at 512 MiB by guffd
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities:
              drop: ["ALL"]
          volumeMounts:
            - name: config
              mountPath: /etc/guff/guffd.json
              subPath: guffd.json
              readOnly: true
            - name: secret
              mountPath: /etc/guff/secret
              readOnly: true
            - name: state
              mountPath: /var/lib/guff       # for "snapshot_out" (an emptyDir: lost with the pod)
      volumes:
        - name: config
          configMap:
            name: guffd-config
        - name: secret
          secret:
            secretName: guffd-secret
            defaultMode: 0440
        - name: state
          emptyDir: {}
