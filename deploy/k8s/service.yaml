# gRPC (HTTP/2, TLS) on 7777 inside the cluster. For clients outside it, change the type to
# LoadBalancer or put a TCP/TLS-passthrough ingress in front (an HTTP/1 ingress will not carry gRPC).
apiVersion: v1
kind: Service
metadata:
  name: guffd
  labels:
    app.kubernetes.io/name: guffd
spec:
  type: ClusterIP
  selector:
    app.kubernetes.io/name: guffd
  ports:
    - name: grpc
      port: 7777
      targetPort: grpc
      protocol: TCP
      appProtocol: grpc
