// The browsable API reference at /api/docs: Swagger UI over the served OpenAPI document. A file,
// not an inline script, so the Content-Security-Policy needs no 'unsafe-inline'.
window.ui = window.SwaggerUIBundle({ url: '/api/openapi.json', dom_id: '#docs', deepLinking: true });
