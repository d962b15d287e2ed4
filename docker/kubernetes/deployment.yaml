# The Image2Mesh service (CPU image, docker/Dockerfile) on Kubernetes:
#   kubectl create secret generic image2mesh \
#     --from-file=admin_token=<file> --from-file=database_url=<file holding postgresql://...>
#   kubectl apply -f docker/kubernetes/
# Every replica reads one PostgreSQL registry (database_url) and one bundle store (the
# ReadWriteMany claim in storage.yaml); a version pushed or activated through any of them is
# served by all within a second.
apiVersion: apps/v1
kind: Deployment
metadata:
  name: image2mesh
  labels:
    app.kubernetes.io/name: image2mesh
spec:
  replicas: 2
  selector:
    matchLabels:
      app.kubernetes.io/name: image2mesh
  strategy:
    type: RollingUpdate
    rollingUpdate:
      maxSurge: 1
      maxUnavailable: 0
  template:
    metadata:
      labels:
        app.kubernetes.io/name: image2mesh
    spec:
      terminationGracePeriodSeconds: 30
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        fsGroup: 10001
        seccompProfile:
          type: RuntimeDefault
      containers:
        - name: image2mesh
          image: image2mesh:0.1.0
          imagePullPolicy: IfNotPresent
          ports:
            - name: http
              containerPort: 8000
          env:
            - name: IMAGE2MESH_DATABASE_URL_FILE
              value: /run/secrets/image2mesh/database_url
            - name: IMAGE2MESH_ADMIN_TOKEN_FILE
              value: /run/secrets/image2mesh/admin_token
            - name: IMAGE2MESH_REGISTRY_SYNC_SECONDS
              value: "1"
            - name: IMAGE2MESH_LOG_JSON
              value: "true"
          # One worker holding the eight shipped categories: 443 MB resident at start, 634 MB after
          # 200 small requests, 770 MB after a few 12 MP photos (measured with `image2mesh serve`).
          resources:
            requests:
              cpu: "1"
              memory: 768Mi
            limits:
              cpu: "2"
              memory: 1536Mi
          startupProbe:  # seeding an empty store and loading eight categories: up to 2.5 min
            httpGet:
              path: /readyz
              port: http
            periodSeconds: 5
            failureThreshold: 30
          readinessProbe:
            httpGet:
              path: /readyz
              port: http
            periodSeconds: 5
            timeoutSeconds: 3
            failureThreshold: 2
          livenessProbe:
            httpGet:
              path: /healthz
              port: http
            periodSeconds: 10
            timeoutSeconds: 3
            failureThreshold: 3
          lifecycle:
            preStop:  # let the Service drop this pod before it stops taking requests
              exec:
                command: ["sleep", "5"]
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities:
              drop: ["ALL"]
          volumeMounts:
            - name: store
              mountPath: /var/lib/image2mesh
            - name: secrets
              mountPath: /run/secrets/image2mesh
              readOnly: true
            - name: tmp
              mountPath: /tmp
      volumes:
        - name: store
          persistentVolumeClaim:
            claimName: image2mesh-store
        - name: secrets
          secret:
            secretName: image2mesh
            defaultMode: 0400
        - name: tmp
          emptyDir:
            sizeLimit: 1Gi
