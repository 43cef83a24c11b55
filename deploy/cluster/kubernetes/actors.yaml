# The actors: a scalable set (`kubectl scale deployment hover-actor --replicas=16`). A failed pod is
# restarted by the Deployment and registers again under its pod name; the run goes on meanwhile.
apiVersion: apps/v1
kind: Deployment
metadata:
  name: hover-actor
spec:
  replicas: 4
  selector:
    matchLabels: {app: hover-actor}
  template:
    metadata:
      labels: {app: hover-actor}
    spec:
      restartPolicy: Always
      containers:
        - name: actor
          image: hover-rs:latest
          command: ["hover-actor"]
          env:
            - {name: HOVER_COORDINATOR, value: "http://hover-coordinator:50051"}
            - name: HOVER_INSTANCE_ID
              valueFrom: {fieldRef: {fieldPath: metadata.name}}
            - name: HOVER_TOKEN
              valueFrom: {secretKeyRef: {name: hover-token, key: token}}
            # TLS (README.md): https:// in HOVER_COORDINATOR; the CA checks the coordinator and the learner.
            # - {name: HOVER_TLS_CA, value: /tls/ca.crt}
          resources:
            requests: {cpu: "8"}
          # volumeMounts:
          #   - {name: tls, mountPath: /tls, readOnly: true}
      # volumes:
      #   - name: tls
      #     secret: {secretName: hover-tls}
