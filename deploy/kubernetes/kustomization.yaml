# kubectl apply -k deploy/kubernetes   (after replacing secret.example.yaml's values,
# or creating the radarplace-tokens Secret yourself and dropping it from this list)
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
namespace: radarplace
resources:
  - namespace.yaml
  - config.yaml
  - secret.example.yaml
  - models.yaml
  - embedding.yaml
  - map.yaml
images:
  - name: radarplace
    newTag: "0.1"
