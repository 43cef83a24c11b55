# The coordinator: one replica with its run directory on a persistent volume (the run state and the
# checkpoint store survive a pod restart), reachable by the other roles as `hover-coordinator:50051`.
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: hover-run
spec:
  accessModes: [ReadWriteOnce]
  resources:
    requests:
      storage: 20Gi
---
apiVersion: apps/v1
kind: Deployment
metadata:
  name: hover-coordinator
spec:
  replicas: 1
  strategy:
    type: Recreate
  selector:
    matchLabels: {app: hover-coordinator}
  template:
    metadata:
      labels: {app: hover-coordinator}
    spec:
      containers:
        - name: coordinator
          image: hover-rs:latest
          command: ["hover", "coordinator", "serve"]
          env:
            - {name: HOVER_CONFIG, value: /config/run.toml}
            - {name: HOVER_RUN_DIR, value: /run/hover}
            - {name: HOVER_LISTEN, value: "0.0.0.0:50051"}
            - name: HOVER_TOKEN
              valueFrom: {secretKeyRef: {name: hover-token, key: token}}
            # TLS (README.md): serve the certificate of the `hover-tls` secret.
            # - {name: HOVER_TLS_CERT, value: /tls/tls.crt}
            # - {name: HOVER_TLS_KEY, value: /tls/tls.key}
          ports:
            - containerPort: 50051
          volumeMounts:
            - {name: run, mountPath: /run/hover}
            - {name: config, mountPath: /config}
            # - {name: tls, mountPath: /tls, readOnly: true}
      volumes:
        - name: run
          persistentVolumeClaim: {claimName: hover-run}
        - name: config
          configMap: {name: hover-run-config}
        # - name: tls
        #   secret: {secretName: hover-tls}
---
apiVersion: v1
kind: Service
metadata:
  name: hover-coordinator
spec:
  selector: {app: hover-coordinator}
  ports:
    - port: 50051
      targetPort: 50051
