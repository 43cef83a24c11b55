# The learner: one replica on a GPU node. It resumes from the coordinator's newest checkpoint when the
# pod is replaced. Actors reach it at the address it advertises (this Service).
apiVersion: apps/v1
kind: Deployment
metadata:
  name: hover-learner
spec:
  replicas: 1
  strategy:
    type: Recreate
  selector:
    matchLabels: {app: hover-learner}
  template:
    metadata:
      labels: {app: hover-learner}
    spec:
      containers:
        - name: learner
          image: hover-rs:latest
          command: ["hover-learner"]
          env:
            - {name: HOVER_COORDINATOR, value: "http://hover-coordinator:50051"}
            - {name: HOVER_LEARNER_LISTEN, value: "0.0.0.0:50052"}
            - {name: HOVER_LEARNER_ADVERTISE, value: "http://hover-learner:50052"}
            - {name: HOVER_LEARNER_OUT, value: /tmp/learner}
            - {name: HOVER_INSTANCE_ID, value: learner}
            - name: HOVER_TOKEN
              valueFrom: {secretKeyRef: {name: hover-token, key: token}}
            # TLS (README.md): https:// in HOVER_COORDINATOR and HOVER_LEARNER_ADVERTISE, the certificate
            # served to the actors, and the CA the coordinator's certificate is checked against.
            # - {name: HOVER_TLS_CERT, value: /tls/tls.crt}
            # - {name: HOVER_TLS_KEY, value: /tls/tls.key}
            # - {name: HOVER_TLS_CA, value: /tls/ca.crt}
          ports:
            - containerPort: 50052
          resources:
            limits:
              nvidia.com/gpu: 1
          # volumeMounts:
          #   - {name: tls, mountPath: /tls, readOnly: true}
      # volumes:
      #   - name: tls
      #     secret: {secretName: hover-tls}
---
apiVersion: v1
kind: Service
metadata:
  name: hover-learner
spec:
  selector: {app: hover-learner}
  ports:
    - port: 50052
      targetPort: 50052
